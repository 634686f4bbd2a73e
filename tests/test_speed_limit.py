"""The joint speed limit inside the optimisers, progress as a predicted channel, the reach of a step, and
the pattern generator's ceiling."""

from __future__ import annotations

import numpy as np
import pytest

from hoapexp.errors import ConfigError, DataError
from hoapexp.regen.model.nlpca import curve_numpy, mlp_numpy
from hoapexp.regen.model.rbf import TimeDelayRBF
from hoapexp.regen.model.sensors import (
    VEL_SCALE,
    backward_velocity,
    heading_velocity,
    sensor_state,
)
from hoapexp.regen.model.synthetic import latent_curve, latent_problem, latent_runs, phase_runs
from hoapexp.regen.objective.terms import Objective, Predicted, Progress
from hoapexp.regen.optimise.latent import Latent3DOptimiser
from hoapexp.regen.optimise.phase import PhaseOptimiser


# ---------------------------------------------------------------------------------------------- vel
def test_vel_channel_is_the_base_velocity_in_its_heading_frame():
    # a base heading 90 degrees left, moving along world +y: forward in its own frame
    yaw = np.pi / 2
    quat = np.array([[np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]])
    v = np.array([[0.0, 0.05, 0.0]])
    np.testing.assert_allclose(heading_velocity(v, quat), [[0.05, 0.0]], atol=1e-12)
    v = np.array([[0.05, 0.0, 0.0]])  # world +x is to its right
    np.testing.assert_allclose(heading_velocity(v, quat), [[0.0, -0.05]], atol=1e-12)
    state = sensor_state(np.zeros((1, 3)), quat, np.zeros((1, 3)), ("gyro", "vel"), base_vel=v)
    np.testing.assert_allclose(state[0, 3:], [0.0, -0.05 * VEL_SCALE], atol=1e-12)
    with pytest.raises(DataError, match="vel"):
        sensor_state(np.zeros((1, 3)), quat, np.zeros((1, 3)), ("gyro", "vel"))


def test_backward_velocity_is_what_a_controller_knows_at_each_sample():
    t = np.arange(6) * 0.01
    pos = np.stack([0.1 * t + t**2, np.zeros(6), np.zeros(6)], axis=1)
    v = backward_velocity(pos, 0.01)
    np.testing.assert_allclose(v[1:, 0], np.diff(pos[:, 0]) / 0.01)
    assert v[0, 0] == v[1, 0]


# ---------------------------------------------------------------------------------------------- Progress
def test_progress_is_a_linear_reward_on_the_predicted_velocity_along_its_direction():
    sensors = ("gyro", "tilt", "vel")
    term = Progress(weight=2.0, direction=[0.0, -3.0])
    assert term.direction == [0.0, -1.0]
    M = term.matrix(4, sensors)
    assert M.shape == (4, 7)
    np.testing.assert_array_equal(M[:, :5], 0.0)
    np.testing.assert_array_equal(M[:, 5:], [[0.0, 2.0]] * 4)  # -weight * direction
    obj = Objective([Predicted("gyro"), term], 4, sensors)
    assert obj.nw == 7 and obj.linear is not None and np.allclose(obj.linear[:, 6], 2.0)
    with pytest.raises(ConfigError, match="vel"):
        Progress(1.0, [1.0, 0.0]).matrix(3, ("gyro",))
    with pytest.raises(ConfigError, match="direction"):
        Progress(1.0).matrix(3, sensors)
    for bad in ([0.0, 0.0], [1.0], "forward", [1.0, float("nan")]):
        with pytest.raises(ConfigError, match="direction"):
            Progress(1.0, bad)
    with pytest.raises(ConfigError, match="steps"):
        Progress(1.0, [1.0, 0.0], steps=0)


def _vel_runs(curve, n_runs=3, T=200, seed=0):
    """Latent runs whose extra two channels are a 'velocity' that grows with the latent step's size, so
    that a Progress term prefers larger steps."""
    runs, thetas = latent_runs(curve, n_runs=n_runs, T=T, seed=seed)
    out = []
    for g, z in runs:
        dz = np.vstack([np.zeros((1, 3)), np.diff(z, axis=0)])
        speed = np.linalg.norm(dz, axis=1)
        vel = np.stack([speed, np.zeros(len(z))], axis=1)
        vel = np.vstack([vel[1:], vel[-1:]])  # the next sample shows the step's progress
        out.append((np.concatenate([g, vel], axis=1), z))
    return out, thetas


def test_latent_objective_pays_for_the_rolled_out_progress():
    """Gamma on the gyro minus weight * direction . vel over F rolled out H steps (the held offset, the
    curve at the rollout step), in the NLP's objective and the grid's; the answer beats every grid point
    of that objective, and a large weight picks the grid's most progress."""
    curve = latent_curve(0)
    runs, thetas = _vel_runs(curve)
    sensors = ["gyro", "vel"]
    model = TimeDelayRBF(input="z", order=2, n_centres=20, seed=0, sensors=sensors,
                         form="rbf_arx").fit(runs[:2])
    H, step, r, w = 3, 0.05, 0.05, 4.0
    opt = Latent3DOptimiser(eps_theta=0.3, tube_radius=r, horizon=H,
                            terms=[Predicted("gyro"), Progress(w, [1.0, 0.0])])
    opt.setup(model, curve, *latent_problem(curve), rollout_step=step)
    (x, zs), th = runs[2], thetas[2]

    def manual(gh, zprev, theta, e):
        total, G, zp, cur = 0.0, gh.copy(), zprev, theta
        for _ in range(H):
            zk = curve_numpy(curve, cur)[0] + r * e
            y = model.predict(G, np.concatenate([zk, zp]))
            total += float(np.sum(y[:3] ** 2)) - w * y[3]
            G, zp, cur = np.concatenate([y, G[:-5]]), zk, cur + step
        return total

    for t in (40, 100, 160):
        gh, zh = np.concatenate([x[t], x[t - 1]]), zs[t - 1]
        e, s = np.array([0.3, -0.2, 0.1]), 0.4
        p = opt._params(gh, zh, th[t - 1])
        got = float(opt.eval_(np.concatenate([e, [s]]), p)[0])
        assert got == pytest.approx(manual(gh, zh, th[t - 1] + 0.3 * s, e), rel=1e-9)
        z, theta, info = opt.step(gh, zh, th[t - 1])
        grid = [manual(gh, zh, th[t - 1] + 0.3 * sg, np.zeros(3)) for sg in opt.grid_s_]
        assert info["objective"] <= min(grid) + 1e-9


# ---------------------------------------------------------------------------------------------- limits
def test_latent_answer_moves_no_joint_farther_than_the_joint_step():
    curve = latent_curve(0)
    runs, thetas = latent_runs(curve, n_runs=3, T=200, seed=1)
    model = TimeDelayRBF(input="z", order=2, n_centres=20, seed=0).fit(runs[:2])
    dec, xm, xs, lo, hi = latent_problem(curve)
    step = 0.02
    free = Latent3DOptimiser(eps_theta=0.6, tube_radius=0.5).setup(model, curve, dec, xm, xs, lo, hi)
    opt = Latent3DOptimiser(eps_theta=0.6, tube_radius=0.5).setup(model, curve, dec, xm, xs, lo, hi,
                                                                  joint_step=step)
    (g, zs), th = runs[2], thetas[2]
    moved_free, bound = [], 0
    for t in range(10, 190, 12):
        gh, zh = np.concatenate([g[t], g[t - 1]]), zs[t - 1]
        q_prev = mlp_numpy(dec, zs[t - 1]) * xs + xm
        z, theta, info = opt.step(gh, zh, th[t - 1])
        q = mlp_numpy(dec, z) * xs + xm
        assert np.max(np.abs(q - q_prev)) <= step + 1e-6, info
        if np.all((q_prev >= lo) & (q_prev <= hi)):
            assert info["joint_violation"] <= 1e-6
        assert np.linalg.norm(z - curve_numpy(curve, theta)[0]) <= 0.5 + 1e-6
        z_f, _, _ = free.step(gh, zh, th[t - 1])
        moved_free.append(np.max(np.abs(mlp_numpy(dec, z_f) * xs + xm - q_prev)))
        bound += np.max(np.abs(q - q_prev)) > step - 1e-4
    # without the limit the answers move farther: the constraint was really in play
    assert max(moved_free) > 2 * step and bound >= 1
    with pytest.raises(ConfigError, match="joint_step"):
        Latent3DOptimiser().setup(model, curve, dec, xm, xs, lo, hi, joint_step=-1.0)
    with pytest.raises(DataError, match="z_hist"):
        opt.step(np.concatenate([g[20], g[19]]), np.zeros(0), th[19])


def test_phase_interval_is_cut_where_the_joints_could_not_follow():
    import casadi

    runs = phase_runs(n_runs=3, T=200, eps_theta=0.6, seed=0)
    model = TimeDelayRBF(seed=0).fit(runs[:2])

    def joints(theta):  # two joints moving 1 and 3 rad per rad of phase
        return casadi.vertcat(theta, 3 * theta)

    step = 0.3  # the second joint follows a phase step of at most 0.1
    opt = PhaseOptimiser(eps_theta=0.6).setup(model, joints=joints, joint_step=step)
    free = PhaseOptimiser(eps_theta=0.6).setup(model)
    g, th = runs[2]
    free_steps = []
    for t in range(5, 195, 10):
        gh, thh = np.concatenate([g[t], g[t - 1]]), np.array([th[t - 1]])
        theta, info = opt.step(gh, thh)
        assert th[t - 1] < theta <= th[t - 1] + 0.1 + 1e-9, info
        free_steps.append(free.step(gh, thh)[0] - th[t - 1])
    assert max(free_steps) > 0.15
    with pytest.raises(ConfigError, match="joint_step"):
        PhaseOptimiser().setup(model, joint_step=0.1)


def test_reach_stops_where_the_joint_step_would_be_exceeded():
    from hoapexp.regen.replay.limits import reacher

    class Pipe:
        def decode(self, z):
            return np.asarray(z, float) @ np.array([[1.0, 0.0], [0.0, 4.0], [0.0, 0.0]])

    class Replay:
        pipeline = Pipe()

        def channel_limits(self):
            return np.array([-10.0, -10.0]), np.array([10.0, 10.0])

    reach = reacher(Replay(), 0.2)
    z = reach(np.zeros(3), np.array([1.0, 1.0, 0.0]))  # the second joint moves 4 per unit: 1/20 of the way
    np.testing.assert_allclose(z, [0.05, 0.05, 0.0], atol=1e-5)
    np.testing.assert_array_equal(reach(np.zeros(3), np.array([0.1, 0.0, 5.0])), [0.1, 0.0, 5.0])


# ---------------------------------------------------------------------------------------------- ceiling
@pytest.mark.slow
def test_ceiling_counts_only_straight_walks_and_tells_the_limit_apart():
    from hoapexp.gait.ceiling import ceiling, sweep
    from hoapexp.robot.loader import load_robot

    trials = sweep(load_robot("hoap2"), periods=(0.6, 0.3), lengths=(0.03,), lifts=(0.025,), steps=8)
    slow, fast = trials
    assert slow.peak_rate < 5.0 < fast.peak_rate  # halving the step period doubles the planned rates
    assert not slow.fell and slow.speed_m_s > 0.03
    c = ceiling(trials, 5.0)
    assert c["within_limit"]["step_period"] == 0.6
    best = max((t for t in trials if t.straight(15.0)), key=lambda t: t.speed_m_s)
    assert c["rate_limited"]["speed_m_s"] == best.speed_m_s
    assert ceiling(trials, 1.0)["within_limit"] is None


# ---------------------------------------------------------------------------------------------- cycle
def test_cycle_offset_numpy_and_casadi_agree_and_followed_recovers_a_deformation():
    import casadi

    from hoapexp.regen.replay.cycle import CycleOffset, check_harmonics, followed

    off = CycleOffset(np.arange(15, dtype=float).reshape(3, 5) / 10, (2, 4))
    th = np.linspace(0, 2 * np.pi, 7)
    np.testing.assert_allclose(np.asarray(off.casadi(casadi.DM(th).T)), off.numpy(th).T, atol=1e-12)
    # an even-harmonic deformation is the same on both steps of a cycle
    np.testing.assert_allclose(off.numpy(th), off.numpy(th + np.pi), atol=1e-12)
    assert CycleOffset.zero().size() == 0.0 and off.size() > 0
    for bad in ([0], [2, 2], "2", [1.5]):
        with pytest.raises(ConfigError, match="harmonics"):
            check_harmonics(bad)
    with pytest.raises(ConfigError, match="A"):
        CycleOffset(np.zeros((3, 4)), (2, 4))

    class Curve:
        def z(self, th):
            th = np.asarray(th, float)
            return np.stack([np.cos(th), np.sin(th), 0 * th], axis=1)

    from dataclasses import dataclass

    @dataclass
    class Rep:
        curve: object
        offset: object = None

        def z_of_theta(self, th):
            z = self.curve.z(th)
            return z if self.offset is None else z + self.offset.numpy(th)

    true = CycleOffset(np.random.default_rng(0).normal(size=(3, 9)) * 0.1, (1, 2, 3, 4))
    th = np.linspace(0, 20, 400)
    got = followed(Rep(Curve(), offset=CycleOffset.zero()), th, Rep(Curve(), true).z_of_theta(th))
    np.testing.assert_allclose(got.A, true.A, atol=1e-10)


def test_cycle_ranking_prefers_straight_walks_by_speed_then_turns_then_falls():
    from hoapexp.regen.optimise.cycle import rank_key

    walks = [
        {"fell": True, "turned": False, "walked_s": 17.0, "travel_speed": 0.3, "heading_drift_deg": 0.0},
        {"fell": False, "turned": True, "walked_s": 5.0, "travel_speed": 0.2, "heading_drift_deg": 50.0},
        {"fell": False, "turned": True, "walked_s": 12.0, "travel_speed": 0.01, "heading_drift_deg": 50.0},
        {"fell": False, "turned": False, "walked_s": 20.0, "travel_speed": 0.3, "heading_drift_deg": -30.0},
        {"fell": False, "turned": False, "walked_s": 20.0, "travel_speed": 0.2, "heading_drift_deg": 20.0},
        {"fell": False, "turned": False, "walked_s": 20.0, "travel_speed": 0.06, "heading_drift_deg": 3.0},
        {"fell": False, "turned": False, "walked_s": 20.0, "travel_speed": 0.11, "heading_drift_deg": -14.0},
    ]
    order = sorted(range(7), key=lambda i: rank_key(walks[i], 15.0, 20.0), reverse=True)
    assert order == [6, 5, 4, 3, 2, 1, 0]


def test_cycle_search_climbs_a_known_landscape_and_is_seeded():
    """A stand-in for walking: speed peaks at a known offset and pace, a walk turns where the first
    offset is large and falls where the pace is high with a small offset. The search must find walks that
    stay up and straight; the same seed gives the same answer."""
    from hoapexp.regen.optimise.cycle import CycleSearch

    target = np.zeros((3, 5))
    target[1, 2] = 0.8

    def walk(c):
        A = c.offset.A
        speed = 0.12 - 0.05 * np.sum((A - target) ** 2) - 0.05 * (c.pace - 0.9) ** 2
        turn = 40.0 * abs(A[0, 0])
        return {"fell": bool(c.pace > 0.97 and A[1, 2] < 0.2), "turned": turn > 45.0,
                "walked_s": 20.0 * min(1.0, 45.0 / max(turn, 1e-9)), "travel_speed": speed,
                "heading_drift_deg": turn}

    cs = CycleSearch(generations=15, population=8, spread=0.2)
    out = cs.search(walk, radius=1.0, floor=0.3, window_s=20.0, seed=3)
    best = out["candidate"]
    # the start (the recorded curve, A = 0, at the setting's pace) falls: the answer stays up, keeps its
    # heading and walks
    assert out["rank"][0] == 2 and out["final"]["travel_speed"] > 0.06 and 0.3 <= best.pace <= 1.0
    assert out["generations"][0]["rank"] <= out["generations"][-1]["rank"] or out["rank"][0] == 2
    assert walk(best)["travel_speed"] == out["final"]["travel_speed"]
    assert out["n_walks"] == 15 * 8 and len(out["generations"]) == 15
    again = cs.search(walk, radius=1.0, floor=0.3, window_s=20.0, seed=3)
    np.testing.assert_array_equal(again["candidate"].offset.A, best.offset.A)
    with pytest.raises(ConfigError, match="population"):
        CycleSearch(population=0)


def test_cycle_rate_sends_only_reachable_points():
    from hoapexp.regen.control.explore import CycleRate
    from hoapexp.regen.replay.limits import reacher

    class Pipe:
        def decode(self, z):
            return np.asarray(z, float)[:, :2] * 3.0

    class Replay:
        pipeline = Pipe()

        def channel_limits(self):
            return np.full(2, -10.0), np.full(2, 10.0)

    def curve(th):
        th = np.asarray(th, float)
        return np.stack([np.cos(th), np.sin(th), 0 * th], axis=1)

    pol = CycleRate(0.3, curve, reacher(Replay(), 0.1))
    pol.reset(0.0)
    prev = curve([0.0])[0]
    for k in range(50):
        theta, z, _ = pol.command(None, k)
        assert np.max(np.abs(3.0 * (z[:2] - prev[:2]))) <= 0.1 + 1e-6
        prev = z
    assert theta == pytest.approx(50 * 0.3)
    # the point sent falls behind the curve's: the joint speed limit at work
    assert np.linalg.norm(z - curve([theta])[0]) > 0.1


def test_the_walk_studys_joint_speed_limit_is_the_robots_unless_set():
    """regen.max_joint_speed null (the default) takes the robot spec's limit; a number overrides it; a
    non-positive one is refused naming the key."""
    from omegaconf import OmegaConf

    from hoapexp.regen.study.settings import settings
    from hoapexp.robot.registry import get_robot

    robot = {"name": "hoap2"}
    assert settings(OmegaConf.create({"robot": robot})).max_joint_speed == get_robot("hoap2").max_joint_speed
    assert settings(OmegaConf.create({"robot": robot, "regen": {}})).max_joint_speed == 5.0
    own = settings(OmegaConf.create({"robot": robot, "regen": {"max_joint_speed": 3.5}}))
    assert own.max_joint_speed == 3.5
    with pytest.raises(ConfigError, match="regen.max_joint_speed"):
        settings(OmegaConf.create({"robot": robot, "regen": {"max_joint_speed": -1}}))

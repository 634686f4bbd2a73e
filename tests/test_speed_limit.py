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

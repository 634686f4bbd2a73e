"""Regeneration: replay of an action, the MuJoCo runs, the learning loop, metrics, the task and its errors.

The fixture fits a small segmentation of a walk-only session (NLPCA + one CNLPCA action), saved like a
segmentation run folder, so the tests do not need the whole soccer segmentation.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch

from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError
from hoapexp.models_io import MLPPhaseModel, load_models

STEPS = 8  # footsteps of the walk-only session


@pytest.fixture(scope="module")
def seg_run(tmp_path_factory):
    from hoapexp.data.soccer import SoccerSession
    from hoapexp.io import save_npz
    from hoapexp.models_io import save_models
    from hoapexp.reduce.nlpca import NLPCA
    from hoapexp.reduce.preprocess import Preprocessor
    from hoapexp.robot.registry import get_robot
    from hoapexp.segment.base import Segment
    from hoapexp.segment.cnlpca import CNLPCA

    torch.set_num_threads(1)
    folder = tmp_path_factory.mktemp("seg")
    rec = SoccerSession(behaviours=["walk"], steps_per_behaviour=STEPS, progress=False).load()
    pre = Preprocessor(channels=list(get_robot("hoap2").motion_joints)).fit(rec)
    X = pre.transform(rec)
    red = NLPCA(max_iter=300, progress=False, seed=0).fit(X)
    Z = red.transform(X)
    cn = CNLPCA(max_iter=200, restarts=2, seed=0).fit(Z)
    save_models(
        folder / "models.npz",
        pre,
        red,
        [cn],
        [Segment(0, len(Z), 0)],
        joint_names=rec.joint_names,
        rate_hz=rec.rate_hz,
        action_labels={0: "walk"},
    )
    save_npz(folder / "latent.npz", t=rec.t, Z=Z, action=np.zeros(len(Z), np.int64))
    return folder, rec, Z


@pytest.fixture(scope="module")
def replay(seg_run):
    """The walk's replay as the walk study builds it: the re-timed curve and the command decoder."""
    from hoapexp.regen.replay.build import load_action
    from hoapexp.regen.study.settings import Regen
    from hoapexp.sim.simulator import Simulator

    folder, rec, _ = seg_run
    sim = Simulator("hoap2")
    s = Regen()
    _, _, rp = load_action(folder, None, sim, s.retime, 0, s.command_decoder, lambda: rec)
    return sim, rp


def test_replay_targets_within_limits_home_elsewhere(replay):
    _, rp = replay
    q = rp.targets_from_theta(np.linspace(0, 4 * np.pi, 500))
    assert q.shape == (500, 25)
    assert np.all(q >= rp.q_lower - 1e-12) and np.all(q <= rp.q_upper + 1e-12)
    others = np.setdiff1d(np.arange(25), rp.channel_cols)
    assert len(others) == 5
    np.testing.assert_allclose(q[:, others], np.tile(rp.home[others], (500, 1)))
    # the decoded legs move over a cycle (a real gait, not a frozen posture)
    assert q[:, rp.channel_cols].std(axis=0).max() > 0.05
    assert 1.0 < rp.phase_rate < 10.0  # rad/s; the gait's cycle is 1.2 s (5.2 rad/s) with starts and stops


def test_flip_phase_reverses_the_curve(seg_run):
    from hoapexp.regen.replay.action import flip_phase

    m = load_models(seg_run[0] / "models.npz").actions[0]
    f = flip_phase(m)
    th = np.linspace(-3, 3, 50)
    np.testing.assert_allclose(f.z(th), m.z(-th), atol=1e-12)
    z = m.z(th)
    np.testing.assert_allclose(np.angle(np.exp(1j * (f.theta(z) + m.theta(z)))), 0.0, atol=1e-9)


def test_plain_replay_walks_forward(replay):
    from hoapexp.regen.study.loop import baseline_run
    from hoapexp.regen.study.metrics import walk_metrics
    from hoapexp.regen.study.plan import gait
    from hoapexp.regen.study.settings import Regen

    sim, rp = replay
    s = Regen(duration_s=4.0)
    run = baseline_run(sim, rp, s, gait(s, rp.phase_rate))
    m = walk_metrics(sim, run)
    assert not m["fell"]
    assert m["distance_m"] > 0.04, m
    assert abs(m["phase_rate_rad_s"] - rp.phase_rate) < 1e-6
    # dynamics cross-check on the recorded states
    assert m["angmom_max_rel_diff"] < 1e-6 and m["angmom_rms"] > 1e-3


def test_a_recorded_start_plays_the_setting_off_then_the_phase_takes_over(seg_run, replay):
    import dataclasses

    from hoapexp.regen.control.execute import run_policy
    from hoapexp.regen.control.explore import ConstantRate
    from hoapexp.regen.replay.action import recorded_start
    from hoapexp.regen.study.metrics import walk_metrics
    from hoapexp.segment.base import Segment

    folder, rec, Z = seg_run
    sim, rp = replay
    segs = load_models(folder / "models.npz").segments
    started = recorded_start(rp, rec, segs, 0, 0.01)
    # the setting-off: from the robot standing still (the session starts at home) to the first steady frame
    f = int(rp.frames[0])
    n = len(started.lead_in)
    cols = [rec.joint_names.index(c) for c in rp.pipeline.channels]
    assert 0 < n <= f and started.lead_in.shape == (n, 25)
    np.testing.assert_allclose(started.lead_in[:, rp.channel_cols], rec.q_cmd[f - n:f][:, cols])
    assert np.abs(rec.q_cmd[f - n + 1] - rec.q_cmd[f - n]).max() < 1e-4  # still where it starts
    assert np.abs(rec.q_cmd[f - n // 2] - rec.q_cmd[f - n // 2 - 1]).max() > 1e-3  # then under way
    assert started.theta0 == pytest.approx(np.mod(rp.theta_data[0], 2 * np.pi))
    assert len(recorded_start(rp, rec, segs, 0, 0.005).lead_in) == 2 * n  # one command per control step
    run = run_policy(sim, started, ConstantRate(rp.phase_rate * 0.01), 3.0, "recorded", blend_s=0.5)
    walking = run.extras["walking"]
    assert len(walking) == 50 + n + 300 and not walking[: 50 + n].any() and walking[50 + n:].all()
    np.testing.assert_allclose(run.recording.q_cmd[50:50 + n], started.lead_in)
    m = walk_metrics(sim, run)
    assert not m["fell"] and m["distance_m"] > 0.03, m
    # without steady cycles, or from another recording: a one-line error
    with pytest.raises(DataError, match="steady"):
        recorded_start(dataclasses.replace(rp, frames=None), rec, segs, 0, 0.01)
    with pytest.raises(DataError, match="segmented"):
        recorded_start(rp, rec, [Segment(0, len(Z) + 5, 0)], 0, 0.01)


def test_command_decoder_fits_commands_better(seg_run):
    from hoapexp.regen.replay.action import command_decoder

    folder, rec, _ = seg_run
    pipe = load_models(folder / "models.npz").pipeline
    cols = [rec.joint_names.index(c) for c in pipe.channels]
    q, qc = rec.q[:, cols], rec.q_cmd[:, cols]
    cd = command_decoder(pipe, q, qc)
    err_new = np.sqrt(np.mean((cd.decode(pipe.encode(q)) - qc) ** 2))
    err_old = np.sqrt(np.mean((pipe.decode(pipe.encode(q)) - qc) ** 2))
    assert err_new < 0.8 * err_old
    with pytest.raises(DataError):
        command_decoder(pipe, q[:5], qc[:5])


def test_random_rate_steps_in_interval():
    from hoapexp.regen.control.explore import RandomRate

    p = RandomRate(0.1, seed=3, low=0.02)
    p.reset(1.0)
    th = [p.command(None, k)[0] for k in range(2000)]
    d = np.diff(np.r_[1.0, th])
    assert d.min() > 0.02 and d.max() <= 0.12 + 1e-15
    p.reset(1.0)
    assert p.command(None, 0)[0] == th[0]  # seeded


def test_random_latent_moves_inside_the_tube_and_keeps_the_limits():
    """RandomLatent: the phase steps as RandomRate's, each point within ``radius`` of the curve at its
    phase, the offsets spread over the ball (not all on the curve or at its edge), moving linearly from one
    draw to the next, seeded; a point whose joints would leave their limits comes closer to the curve."""
    from hoapexp.regen.control.explore import RandomLatent

    def curve(th):
        th = np.asarray(th, float)
        return np.stack([np.cos(th), np.sin(th), 0.1 * th], axis=1)

    r, hold = 0.05, 5
    p = RandomLatent(0.1, seed=4, radius=r, curve=curve, feasible=lambda z: True, low=0.02, hold=hold)
    p.reset(1.0)
    out = [p.command(None, k) for k in range(3000)]
    th = np.array([o[0] for o in out])
    z = np.array([o[1] for o in out])
    d = np.diff(np.r_[1.0, th])
    assert d.min() > 0.02 and d.max() <= 0.12 + 1e-15
    off = np.linalg.norm(z - curve(th), axis=1)
    assert off.max() <= r * (1 + 1e-12)
    assert np.median(off) > 0.3 * r and np.mean(off < 0.5 * r) > 0.1
    # within one hold the offset moves linearly: equal differences of the offset over its steps
    e = (z - curve(th)) / r
    de = np.diff(e[hold - 1:2 * hold], axis=0)
    np.testing.assert_allclose(de, np.broadcast_to(de[0], de.shape), atol=1e-12)
    p.reset(1.0)
    again = p.command(None, 0)
    assert again[0] == th[0] and np.array_equal(again[1], z[0])  # seeded
    # joints "out of limits" beyond 0.01 of the curve (a callable that knows the phase p is at): every
    # point comes within it, halved towards the curve
    phase = {}
    q = RandomLatent(0.1, seed=4, radius=r, curve=curve, low=0.02, hold=hold,
                     feasible=lambda zz: np.linalg.norm(zz - curve([phase["th"]])[0]) <= 0.01)
    q.reset(1.0)
    zq = []
    for k in range(500):
        phase["th"] = th[k]  # q draws the same phases as p
        zq.append(q.command(None, k)[1])
    offq = np.linalg.norm(np.array(zq) - curve(th[:500]), axis=1)
    assert offq.max() <= 0.0101


def test_shifted_phase_model_equals_F_with_true_history():
    from hoapexp.regen.control.optimised import ShiftedPhaseModel
    from hoapexp.regen.model.rbf import TimeDelayRBF
    from hoapexp.regen.model.synthetic import phase_runs

    F = TimeDelayRBF(order=2, n_centres=12, seed=0).fit(phase_runs(n_runs=2, T=200, seed=0))
    S = ShiftedPhaseModel(F, 0.03).to_casadi()
    g = np.random.default_rng(0).normal(size=6)
    out = np.asarray(S(g, [1.2, 0.9 + 0.03])).ravel()
    np.testing.assert_allclose(out, F.predict(g, [1.2, 0.9]), atol=1e-10)


def _cfg(folder, *extra):
    from hoapexp.config_check import compose

    return compose(
        [
            "+experiment=walk_opt_paper",
            f"regen.segmentation_run={folder}",
            "data.behaviours=[walk]",
            f"data.steps_per_behaviour={STEPS}",
            "progress=false",
            "regen.duration_s=2",
            "regen.iterations=1",
            "regen.explore.runs=1",
            "regen.speedup.factors=[3]",
            "regen.speedup.duration_s=1",
            "regen.speedup.ceiling=false",
            "regen.speedup.cycle.generations=1",
            "regen.speedup.cycle.population=2",
            "regen.check_every=25",
            "sensorimotor.n_centres=10",
            "optimisers.phase.dense_grid=200",
            *extra,
        ]
    )


def test_walk_opt_smoke(seg_run, tmp_path):
    from hoapexp.app import run
    from hoapexp.regen.control.execute import EXTRA_KEYS, Run

    out = tmp_path / "walk"
    metrics = run(_cfg(seg_run[0]), out)
    names = sorted(p.name for p in (out / "runs").glob("*.npz"))
    for n in (
        "baseline.npz",
        "explore0.npz",
        "phase_iter1.npz",
        "latent3d_iter1.npz",
        "baseline_x3.npz",
        "phase_x3_iter1.npz",
        "latent3d_x3_iter1.npz",
    ):
        assert n in names
    with np.load(out / "runs" / "phase_iter1.npz") as z:
        for k in (
            "t",
            "q",
            "q_cmd",
            "gyro",
            "acc",
            "base_pos",
            "base_quat",
            "foot_force",
            "joint_names",
            "dt",
            *EXTRA_KEYS,
        ):
            assert k in z.files, k
    rec = Recording.load(out / "runs" / "baseline.npz")
    assert rec.q.shape[1] == 25 and rec.dt == pytest.approx(0.01)
    r = Run.load(out / "runs" / "phase_iter1.npz")
    assert np.isfinite(r.extras["solve_time_s"][r.extras["walking"]]).all()
    assert (out / "metrics.json").is_file() and (out / "gyro_traces.png").is_file()
    assert (out / "phase_curve_phase.png").is_file()
    for key in ("baseline", "exploration", "optimisers", "speedups", "dynamics_check", "action"):
        assert key in metrics
    it = metrics["optimisers"]["phase"]["iterations"][0]
    for key in (
        "gyro_rms",
        "distance_m",
        "speed_m_s",
        "heading_drift_deg",
        "lateral_drift_m",
        "fell",
        "angmom_rms",
        "angmom_max_rel_diff",
        "solve_ms_median",
        "solve_ms_p95",
        "nlp_fallbacks",
        "gyro_rms_ratio",
        "model_held_out_rms",
        "dense_check",
    ):
        assert key in it, key
    assert len(it["gyro_rms"]) == 3
    assert it["dense_check"]["matches_dense"] == 1.0  # the phase NLP's answer is the interval's best
    assert metrics["dynamics_check"]["angmom_max_rel_diff"] < 1e-6
    x3 = metrics["speedups"]["x3"]
    # the latent optimiser's new cycle, its step-by-step walk around it, and the one of the two it keeps
    assert set(x3) == {"baseline", "phase", "cycle", "latent3d_steps", "latent3d"}
    assert x3["latent3d"]["from"] in ("the new cycle", "step-by-step on the new cycle")
    kept = x3["cycle"] if x3["latent3d"]["from"] == "the new cycle" else x3["latent3d_steps"]
    assert x3["latent3d"]["distance_m"] == kept["distance_m"]
    assert x3["cycle"]["search"]["n_walks"] == 2 and len(x3["cycle"]["search"]["generations"]) == 1
    assert metrics["action"]["id"] == 0 and metrics["action"]["label"] == "walk"
    # the versions the figures depend on (a MuJoCo upgrade moves every walk)
    import mujoco

    assert metrics["versions"]["mujoco"] == mujoco.__version__ and metrics["versions"]["casadi"]


def test_bench_lookahead_on_a_walk_opt_folder(seg_run, tmp_path, capsys):
    """benchmarks/bench_lookahead.py reads a run folder (its config and recordings) and prints its table."""
    import importlib.util

    from omegaconf import OmegaConf

    from hoapexp.app import run

    out = tmp_path / "walk"
    cfg = _cfg(seg_run[0], "regen.speedup.factors=[]", "regen.optimisers=[phase]")
    run(cfg, out)
    (out / ".hydra").mkdir()
    old = OmegaConf.to_container(cfg)
    del old["sensorimotor"]["form"]  # a folder made before the option existed: its class still takes it
    OmegaConf.save(OmegaConf.create(old), out / ".hydra" / "config.yaml")
    path = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_lookahead.py"
    spec = importlib.util.spec_from_file_location("bench_lookahead", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    argv = ["--run", str(out), "--duration", "1", "--horizons", "2", "--candidates", "2", "--speedups"]
    assert bench.main([*argv, "--model-check", "--model", "sensors=[gyro,tilt]", "order=3",
                       "form=rbf_arx"]) == 0
    text = capsys.readouterr().out
    assert "lookahead H=2" in text and "baseline" in text
    assert "model check, H=2" in text and "F rollout on a held-out recording" in text
    assert "F (rbf_arx, 10 centres, order 3, sensors ['gyro', 'tilt'])" in text
    # the model check alone, with a per-weight horizon: no lookahead rows
    assert bench.main([*argv, "--check-only", "--lambda-steps", "2", "2", "1"]) == 0
    text = capsys.readouterr().out
    assert "model check, H=2" in text and "lookahead H=2" not in text and "dist ratio" not in text
    with pytest.raises(SystemExit):  # a weight's steps beyond a horizon: argparse's error, exit 2
        bench.main([*argv, "--lambda-steps", "3", "2", "1"])
    for bad in ("bogus=1", "_target_=x"):
        with pytest.raises(SystemExit, match=f"--model '{bad}'"):
            bench.main([*argv, "--model-check", "--model", bad])
    # no horizons: the plain replay only, rebuilt as the run built it, so its row is the run's own baseline
    # (the thread count matters on the full walk, whose replay networks are larger: not visible here)
    capsys.readouterr()
    assert bench.main(["--run", str(out), "--duration", "2", "--horizons", "--speedups"]) == 0
    row = next(line.split() for line in capsys.readouterr().out.splitlines() if line.startswith("x1 "))
    assert row[1] == "baseline"
    metrics = json.loads((out / "metrics.json").read_text())
    np.testing.assert_allclose([float(v) for v in row[2:5]], metrics["baseline"]["gyro_rms"], atol=6e-4)


@pytest.mark.parametrize("eps", ["0", "7.0", "-0.1"])
def test_bad_eps_theta(seg_run, tmp_path, eps):
    from hoapexp.app import run

    with pytest.raises(ConfigError, match="eps_theta"):
        run(_cfg(seg_run[0], f"optimisers.phase.eps_theta={eps}"), tmp_path / "e")


def test_bad_latent_eps(seg_run, tmp_path):
    from hoapexp.app import run

    with pytest.raises(ConfigError, match="optimisers.latent3d.eps_theta"):
        run(_cfg(seg_run[0], "optimisers.latent3d.eps_theta=10"), tmp_path / "e")


def test_missing_action(seg_run, tmp_path):
    from hoapexp.app import run

    with pytest.raises(DataError, match="no action 5"):
        run(_cfg(seg_run[0], "regen.action=5"), tmp_path / "a")
    assert not (tmp_path / "a" / "runs").exists()
    with pytest.raises(DataError, match="no action matched to 'kick'.*0 \\(walk\\)"):
        run(_cfg(seg_run[0], "regen.action=kick"), tmp_path / "k")


def test_an_action_by_its_behaviour():
    from types import SimpleNamespace

    from hoapexp.regen.replay.build import choose_action
    from hoapexp.segment.base import Segment

    models = SimpleNamespace(segments=[Segment(0, 10, 0), Segment(10, 30, 1)], actions=[object(), object()],
                             action_labels={0: "walk", 1: "side_step_right"})
    assert choose_action(models, "side_step_right", Path(".")) == 1
    assert choose_action(models, None, Path(".")) == 0 and choose_action(models, 1, Path(".")) == 1


def test_missing_models(tmp_path):
    from hoapexp.app import run

    (tmp_path / "empty").mkdir()
    with pytest.raises(DataError, match="no models.npz"):
        run(_cfg(tmp_path / "empty"), tmp_path / "m")


# (override, the key its error names): each stops with a ConfigError before any work
L = "hoapexp.regen.objective"
BAD_REGEN = [
    ("regen.optimisers=[phase,bogus]", "regen.optimisers"),
    ("optimisers.latent3d.bogus=1", "optimisers.latent3d.bogus"),
    ("+regen.wrong=1", "regen.wrong"),
    ("regen.speedup.iterations=0", "regen.speedup.iterations"),
    # above phase_floor (0.8), negative, not a number
    ("regen.speedup.floor=0.9", "regen.speedup.floor"),
    ("regen.speedup.floor=-0.1", "regen.speedup.floor"),
    ("regen.speedup.floor=true", "regen.speedup.floor"),
    ("sensorimotor.sensors=[tilt]", "sensorimotor.sensors"),
    ("+regen.retime.bogus=1", "regen.retime.bogus"),
    ("regen.retime.period_tol=2", "regen.retime.period_tol"),
    ("regen.seed=-1", "regen.seed"),
    ("regen.start=standing", "regen.start"),
    ("regen.seed=1.5", "regen.seed"),
    # cost terms: each named by its key path
    (f"+regen.cost.phase.rate={{_target_:{L}.Rate,weight:-1}}", "regen.cost.phase.rate.weight"),
    (f"+regen.cost.phase.change={{_target_:{L}.RateChange,weight:-1}}", "regen.cost.phase.change.weight"),
    (f"+regen.cost.phase.lag={{_target_:{L}.Lag,weight:-1}}", "regen.cost.phase.lag.weight"),
    (f"+regen.cost.phase.lag={{_target_:{L}.Lag,weight:1,steps:0}}", "regen.cost.phase.lag.steps"),
    (f"+regen.cost.phase.lag={{_target_:{L}.Lag,weight:1,integral_steps:-5}}",
     "regen.cost.phase.lag.integral_steps"),
    (f"+regen.cost.phase.lag={{_target_:{L}.Lag,bogus:1}}", "regen.cost.phase.lag.bogus"),
    ("+regen.cost.phase.lag={weight:1}", "regen.cost.phase.lag._target_"),
    ("+regen.speedup.cost.phase.gyro.weights=[1.0,-1.0,1.0]", "regen.speedup.cost.phase.gyro.weights"),
    ("+regen.cost.bogus={}", "regen.cost.bogus"),
    ("+regen.speedup.cost.bogus={}", "regen.speedup.cost.bogus"),
    ("sensorimotor.form=arx", "sensorimotor.form"),
    ("+regen.speedup.phase.bogus=1", "regen.speedup.phase.bogus"),
    ("+regen.speedup.phase.rollout_rate=fast", "regen.speedup.phase.rollout_rate"),
    ("+regen.speedup.latent3d.bogus=1", "regen.speedup.latent3d.bogus"),
    ("+regen.speedup.latent3d.rollout_rate=fast", "regen.speedup.latent3d.rollout_rate"),
    ("+regen.speedup.latent3d.horizon=0", "regen.speedup.latent3d.horizon"),
    ("optimisers.phase.rollout_rate=fast", "optimisers.phase.rollout_rate"),
    # a weighted channel F does not predict (sensors [gyro]), before any work
    (f"+regen.cost.phase.tilt={{_target_:{L}.Predicted,channel:tilt,weights:[1.0,1.0]}}",
     "regen.cost.phase.tilt.channel"),
    (f"+regen.speedup.cost.latent3d.tilt={{_target_:{L}.Predicted,channel:tilt,weights:[1.0,1.0]}}",
     "regen.speedup.cost.latent3d.tilt.channel"),
    # fewer weights than the gyro's three
    ("regen.cost.phase.gyro.weights=[1.0,1.0]", "regen.cost.phase.gyro.weights"),
    ("regen.explore.eps_theta=0", "regen.explore.eps_theta"),
    # a latent3d setting is named at its own key, not as the phase optimiser's
    ("optimisers.latent3d.horizon=0", "optimisers.latent3d.horizon"),
    ("optimisers.latent3d.tube_radius=-1", "optimisers.latent3d.tube_radius"),
    ("optimisers.latent3d.eps_theta=9", "optimisers.latent3d.eps_theta"),
    ("regen.explore.eps_theta=7", "regen.explore.eps_theta"),
    ("regen.explore.latent_runs=-1", "regen.explore.latent_runs"),
    ("regen.explore.latent_hold_steps=0", "regen.explore.latent_hold_steps"),
    # walk_opt_paper's horizon is 1; one value per weight
    ("+regen.cost.phase.gyro.steps=[1,1,2]", "regen.cost.phase.gyro.steps"),
    ("+regen.cost.phase.gyro.steps=[1,1]", "regen.cost.phase.gyro.steps"),
]


@pytest.mark.parametrize("override,key", BAD_REGEN)
def test_bad_regen_values(seg_run, tmp_path, override, key):
    from hoapexp.app import run

    with pytest.raises(ConfigError, match=key):
        run(_cfg(seg_run[0], override), tmp_path / "k")


def test_walk_opt_with_a_sensory_state_horizon_and_speedup_floor(seg_run, tmp_path):
    """sensors=[gyro, tilt] and a horizon run end to end for both optimisers; at 3x the interval starts at
    regen.speedup.floor x the faster step and ends where the 1x one ends, scaled by 3."""
    from hoapexp.app import run

    cfg = _cfg(seg_run[0], "sensorimotor.sensors=[gyro,tilt]", "optimisers.phase.horizon=3",
               "regen.speedup.floor=0.3", "regen.check_every=10")
    metrics = run(cfg, tmp_path / "w")
    it = metrics["optimisers"]["phase"]["iterations"][0]
    assert it["dense_check"]["matches_dense"] == 1.0 and len(it["model_held_out_rms"]) == 3
    assert np.isfinite(metrics["optimisers"]["latent3d"]["final"]["gyro_rms"]).all()
    step = metrics["baseline"]["phase_rate_rad_s"] * 0.01
    x3 = metrics["speedups"]["x3"]["phase"]
    eps = float(cfg.optimisers.phase.eps_theta)
    assert x3["phase_floor_rad"] == pytest.approx(0.3 * 3 * step)
    assert x3["phase_floor_rad"] + x3["eps_theta"] == pytest.approx(3 * (0.8 * step + eps))


def test_walk_opt_with_the_rbf_arx_form_and_a_lag_cost(seg_run, tmp_path):
    """form=rbf_arx (both optimisers: theta and z scheduling) and a lag cost run end to end; the faster
    gaits drop it (regen.speedup.cost); the NLP still matches its dense grid."""
    from hoapexp.app import run

    cfg = _cfg(seg_run[0], "sensorimotor.form=rbf_arx", "sensorimotor.order=3", "optimisers.phase.horizon=3",
               f"+regen.cost.phase.lag={{_target_:{L}.Lag,weight:1}}",
               "+regen.speedup.cost.phase={lag:null}", "regen.check_every=10")
    metrics = run(cfg, tmp_path / "w")
    it = metrics["optimisers"]["phase"]["iterations"][0]
    assert it["dense_check"]["matches_dense"] == 1.0
    assert np.isfinite(it["model_held_out_rms"]).all()
    assert np.isfinite(metrics["optimisers"]["latent3d"]["final"]["gyro_rms"]).all()
    assert metrics["optimisers"]["phase"]["lag_cost"] == 1.0
    assert metrics["speedups"]["x3"]["phase"]["lag_cost"] == 0.0


def test_walk_opt_speedup_settings_set_the_faster_gaits_optimisers(seg_run, tmp_path):
    """regen.speedup.phase and regen.speedup.latent3d change the optimisers at the faster gaits only: here a
    longer horizon that holds each candidate's rate; metrics.json records both settings of each."""
    from hoapexp.app import run

    cfg = _cfg(seg_run[0], "sensorimotor.form=rbf_arx", "optimisers.phase.horizon=3",
               "+regen.speedup.phase={horizon: 6, rollout_rate: held}", "optimisers.latent3d.horizon=2",
               "+regen.speedup.latent3d={horizon: 4, rollout_rate: held}", "regen.check_every=10")
    metrics = run(cfg, tmp_path / "w")
    oc = metrics["optimiser_config"]
    assert (oc["phase"]["horizon"], oc["phase"]["rollout_rate"]) == (3, "nominal")
    assert (oc["phase@speedup"]["horizon"], oc["phase@speedup"]["rollout_rate"]) == (6, "held")
    assert (oc["latent3d"]["horizon"], oc["latent3d"]["rollout_rate"]) == (2, "nominal")
    assert (oc["latent3d@speedup"]["horizon"], oc["latent3d@speedup"]["rollout_rate"]) == (4, "held")
    for kind in ("phase", "latent3d"):
        assert np.isfinite(metrics["speedups"]["x3"][kind]["gyro_rms"]).all()


def test_explore_eps_theta_sets_iteration_0s_interval(seg_run, tmp_path):
    """regen.explore.eps_theta: a latent-only run explores with the given eps (here the phase optimiser's
    0.021, as a run of both optimisers does), not with its own 0.017; metrics.json records it."""
    from hoapexp.app import run
    from hoapexp.regen.control.execute import Run

    cfg = _cfg(seg_run[0], "regen.optimisers=[latent3d]", "regen.speedup.factors=[]", "regen.check_every=0",
               "regen.explore.eps_theta=0.021", "regen.explore.hold_steps=1")
    out = tmp_path / "w"
    metrics = run(cfg, out)
    assert metrics["explore_eps_theta"] == pytest.approx(0.021)
    assert metrics["optimisers"]["latent3d"]["eps_theta"] == pytest.approx(0.017)
    r = Run.load(out / "runs" / "explore0.npz")
    steps = np.diff(r.extras["theta"][r.extras["walking"]])
    delta = 0.8 * metrics["action"]["phase_rate_rad_s"] * 0.01
    assert steps.min() > delta and steps.max() <= delta + 0.021 + 1e-12
    assert steps.max() > delta + 0.017  # wider than the latent optimiser's own interval


def test_latent_exploration_runs_go_to_the_latent_F_alone(seg_run, tmp_path):
    """regen.explore.latent_runs: that many runs move the latent point off the curve, inside the latent
    optimiser's tube (optimisers.latent3d.tube_radius) and the joint limits; they are saved and reported with
    the exploration, and only the latent optimiser's F is fitted on them (its training runs count them)."""
    from hoapexp.app import run
    from hoapexp.regen.control.execute import Run
    from hoapexp.regen.study.settings import settings
    from hoapexp.tasks.regen import action_replay

    cfg = _cfg(seg_run[0], "regen.explore.latent_runs=2", "optimisers.latent3d.tube_radius=0.02",
               "regen.speedup.factors=[]", "regen.check_every=0")
    out = tmp_path / "w"
    metrics = run(cfg, out)
    names = [e["name"] for e in metrics["exploration"]]
    assert names == ["explore0", "explore_latent0", "explore_latent1"]
    n = {k: metrics["optimisers"][k]["iterations"][0]["n_train_runs"] for k in ("phase", "latent3d")}
    assert n == {"phase": 2, "latent3d": 4}  # the baseline and explore0, and the two off the curve
    rz = Run.load(out / "runs" / "explore_latent1.npz")
    w = rz.extras["walking"]
    th, z = rz.extras["theta"][w], rz.extras["z"][w]
    replay = action_replay(cfg, settings(cfg), seg_run[0])[3]  # as the run built it
    off = np.linalg.norm(z - replay.z_of_theta(th), axis=1)
    assert off.max() <= 0.02 * (1 + 1e-9) and np.median(off) > 0.004
    lo, hi = replay.channel_limits()
    q = replay.pipeline.decode(z)
    assert (q >= lo).all() and (q <= hi).all()
    assert not np.array_equal(rz.extras["theta"], Run.load(out / "runs" / "explore0.npz").extras["theta"])


def test_latent_explore_hold_steps_gives_the_latent_F_its_own_exploration(seg_run, tmp_path):
    """regen.explore.latent_hold_steps other than regen.explore.hold_steps: the latent optimiser's F is
    fitted on exploration runs of its own (explore_l0, ..., the same seeds, each random step held that many
    control steps), the phase optimiser's on explore0, ...; at a faster gait each optimiser explores with
    its own hold and its own interval, saved under its own name."""
    from hoapexp.app import run
    from hoapexp.regen.control.execute import Run

    cfg = _cfg(seg_run[0], "regen.explore.hold_steps=1", "regen.explore.latent_hold_steps=5",
               "regen.check_every=0")
    out = tmp_path / "w"
    metrics = run(cfg, out)
    assert [e["name"] for e in metrics["exploration"]] == ["explore0", "explore_l0"]
    n = {k: metrics["optimisers"][k]["iterations"][0]["n_train_runs"] for k in ("phase", "latent3d")}
    assert n == {"phase": 2, "latent3d": 2}  # the baseline and one exploration each

    def steps(name):
        r = Run.load(out / "runs" / f"{name}.npz")
        return np.diff(r.extras["theta"][r.extras["walking"]])

    def changes(st):  # how often the random step changes
        return int(np.sum(np.abs(np.diff(st)) > 1e-12))

    for one, held in (("explore0", "explore_l0"), ("explore_x3_phase_0", "explore_x3_latent3d_0")):
        a, b = steps(one), steps(held)
        assert changes(a) > 0.8 * len(a)  # a new step (nearly) every control step
        assert 0 < changes(b) <= len(b) / 5 + 2  # held 5 steps
    # the faster gait's two explorations differ in their interval too: walk_opt_paper's eps 0.021 and 0.017
    k3 = metrics["speedups"]["x3"]
    assert k3["phase"]["eps_theta"] != pytest.approx(k3["latent3d_steps"]["eps_theta"])
    # one setting for both: one set, as before
    metrics = run(_cfg(seg_run[0], "regen.explore.latent_hold_steps=1", "regen.speedup.factors=[]",
                       "regen.check_every=0"), tmp_path / "v")
    assert [e["name"] for e in metrics["exploration"]] == ["explore0"]
    # the latent optimiser alone with its own hold: only its own set
    metrics = run(_cfg(seg_run[0], "regen.optimisers=[latent3d]", "regen.explore.hold_steps=1",
                       "regen.explore.latent_hold_steps=5", "regen.speedup.factors=[]",
                       "regen.check_every=0"),
                  tmp_path / "u")
    assert [e["name"] for e in metrics["exploration"]] == ["explore_l0"]


def test_eps_sweep_study_of_two_walk_opt_runs(seg_run, tmp_path):
    """experiments/eps_sweep.py on a sweep folder of two finished walk_opt_paper jobs (eps_theta 0.015 and
    0.021, each folder with Hydra's .hydra/config.yaml): one table, a row per job and controller, and one
    figure."""
    import csv
    import subprocess
    import sys

    from omegaconf import OmegaConf

    from hoapexp.app import run
    from hoapexp.paths import PROJECT_ROOT

    finals = {}
    for i, eps in enumerate((0.015, 0.021)):
        cfg = _cfg(seg_run[0], f"optimisers.phase.eps_theta={eps}", "regen.speedup.factors=[]",
                   "regen.check_every=0")
        job = tmp_path / f"{i}_optimisers.phase.eps_theta={eps}"
        (job / ".hydra").mkdir(parents=True)
        (job / ".hydra" / "config.yaml").write_text(OmegaConf.to_yaml(cfg))
        finals[eps] = run(cfg, job)["optimisers"]["phase"]["final"]["gyro_rms"]
    r = subprocess.run([sys.executable, "experiments/eps_sweep.py", str(tmp_path)], capture_output=True,
                       text=True, cwd=str(PROJECT_ROOT), timeout=120)
    assert r.returncode == 0, r.stderr
    with open(tmp_path / "eps_sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(float(x["eps_theta"]), x["controller"]) for x in rows] == [
        (e, k) for e in (0.015, 0.021) for k in ("baseline", "phase", "latent3d")]
    for x in rows:
        if x["controller"] == "phase":
            assert float(x["gyro_z"]) == pytest.approx(finals[float(x["eps_theta"])][2])
            assert float(x["own_eps_theta"]) == pytest.approx(float(x["eps_theta"]))
        if x["controller"] == "latent3d":  # the sweep of optimisers.phase.eps_theta leaves the latent's own
            assert float(x["own_eps_theta"]) == pytest.approx(0.017)
    assert (tmp_path / "eps_sweep.png").stat().st_size > 10_000


def test_phase_model_type():
    # the replay's curve is an MLPPhaseModel: the latent optimiser takes its decoder layers as they are
    assert hasattr(MLPPhaseModel, "z") and hasattr(MLPPhaseModel, "theta")


def test_retime_curve_steady_cycles(seg_run):
    from hoapexp.regen.replay.action import measure_phase
    from hoapexp.regen.replay.retime import retime_curve, steady_cycles
    from hoapexp.segment.base import Segment

    folder, _, Z = seg_run
    m = load_models(folder / "models.npz")
    segs = [Segment(0, len(Z), 0)]
    assert measure_phase(m.actions[0], Z, segs, 100.0)[0] == 1  # the fixture's curve runs forward
    rt = retime_curve(m.actions[0], Z, segs, 100.0, margin_s=1.0, hidden=12, seed=0)
    # the gait's cycle is two 0.6 s steps: the re-timed phase rate is 2 pi / 1.2 s
    assert rt.n_cycles >= 1 and rt.rate == pytest.approx(2 * np.pi / 1.2, rel=0.03)
    # phi is uniform in time within each cycle, and the wider curve fits the cycles' latent points
    assert np.allclose(np.diff(rt.phi)[np.diff(rt.frames) == 1] * 100.0, rt.rate, rtol=0.03)
    err = np.sqrt(np.mean((rt.curve.z(rt.phi) - Z[rt.frames]) ** 2))
    assert err < 0.05 * Z[rt.frames].std(), err
    dphi = np.angle(np.exp(1j * (rt.curve.theta(Z[rt.frames]) - rt.phi)))
    assert np.sqrt(np.mean(dphi**2)) < 0.05
    with pytest.raises(DataError, match="no whole cycle"):
        steady_cycles(m.actions[0], Z, segs, 100.0, margin_s=1e3)


def test_the_runs_seed_refits_the_replay_the_learning_seed_does_not(seg_run):
    """The re-timed curve (so the baseline walk) follows the seed it is given, the run's; regen.seed is the
    learning's alone (null: the run's)."""
    from hoapexp.regen.replay.build import build_replay
    from hoapexp.regen.study.settings import Regen, Retime, learning_seed
    from hoapexp.sim.simulator import Simulator

    folder, _, Z = seg_run
    m, sim = load_models(folder / "models.npz"), Simulator("hoap2")
    th = np.linspace(0.0, 2 * np.pi, 50)
    ref = build_replay(m, Z, 0, sim, retime=Retime(), seed=0).curve.z(th)
    again = build_replay(m, Z, 0, sim, retime=Retime(), seed=0).curve.z(th)
    own = build_replay(m, Z, 0, sim, retime=Retime(), seed=5).curve.z(th)
    np.testing.assert_array_equal(again, ref)
    assert np.abs(own - ref).max() > 1e-6
    assert learning_seed(Regen(), 7) == 7 and learning_seed(Regen(seed=3), 7) == 3


def test_curve_decoder_fits_commands_better(seg_run):
    from hoapexp.regen.replay.action import command_decoder
    from hoapexp.regen.replay.retime import curve_decoder, retime_curve
    from hoapexp.segment.base import Segment

    folder, rec, Z = seg_run
    m = load_models(folder / "models.npz")
    pipe = m.pipeline
    cols = [rec.joint_names.index(c) for c in pipe.channels]
    rt = retime_curve(m.actions[0], Z, [Segment(0, len(Z), 0)], 100.0, margin_s=1.0)
    zc, qc = rt.curve.z(rt.phi), rec.q_cmd[rt.frames][:, cols]
    old = command_decoder(pipe, rec.q[:, cols], rec.q_cmd[:, cols])
    err_old = np.sqrt(np.mean((old.decode(zc) - qc) ** 2))
    last = curve_decoder(pipe, zc, qc, refine_iters=0)
    err_last = np.sqrt(np.mean((last.decode(zc) - qc) ** 2))
    full = curve_decoder(pipe, zc, qc, refine_iters=100)
    err_full = np.sqrt(np.mean((full.decode(zc) - qc) ** 2))
    assert err_full <= err_last < err_old, (err_full, err_last, err_old)
    np.testing.assert_allclose(full.encode(rec.q[:50, cols]), pipe.encode(rec.q[:50, cols]))  # same latent


def test_rate_term():
    """The Rate term: weight 0 is the papers' Gamma; a heavy one pins the step to the nominal one (the true
    step, with the policy's floor as history_shift), and the NLP still matches its dense grid."""
    from hoapexp.regen.model.rbf import TimeDelayRBF
    from hoapexp.regen.model.synthetic import phase_runs
    from hoapexp.regen.objective import Predicted, Rate
    from hoapexp.regen.optimise.phase import PhaseOptimiser

    F = TimeDelayRBF(order=2, n_centres=12, seed=0).fit(phase_runs(n_runs=2, T=200, seed=0))
    gyro = Predicted("gyro", (1.0, 1.0, 1.0))
    base = PhaseOptimiser(eps_theta=0.1, dense_grid=400)
    g = np.random.default_rng(1).normal(scale=0.2, size=6)
    same = PhaseOptimiser(eps_theta=0.1, dense_grid=400, terms=[gyro, Rate(0.0)]).setup(F, rollout_step=0.05)
    base.setup(F)
    assert same.step(g, [1.0])[0] == pytest.approx(base.step(g, [1.0])[0], abs=1e-12)
    pinned = PhaseOptimiser(eps_theta=0.1, dense_grid=400, terms=[gyro, Rate(1e4)]).setup(
        F, rollout_step=0.05, history_shift=0.01)
    th, info = pinned.step(g, [1.0])
    assert th - 1.0 == pytest.approx(0.05 - 0.01, abs=2e-3)
    _, f_dense = pinned.dense_search(g, [1.0])
    assert info["objective"] <= f_dense + 1e-9
    with pytest.raises(ConfigError, match="weight"):
        Rate(-1.0)
    with pytest.raises(ConfigError, match="rollout_step"):  # a phase term needs the nominal step
        PhaseOptimiser(terms=[gyro, Rate(1.0)]).setup(F)


def test_lag_cost_pulls_towards_the_replays_schedule():
    """weight ((theta_ref - theta_t) / (steps x nominal step))^2 is added to Gamma at every phase (grid, NLP
    and dense search alike), a heavy one makes the policy follow the plain replay's phases theta0 + (k+1)
    step, and the reference is the step's ``extra``."""
    from hoapexp.errors import DataError
    from hoapexp.regen.control.optimised import PhasePolicy
    from hoapexp.regen.model.rbf import TimeDelayRBF
    from hoapexp.regen.model.synthetic import phase_runs
    from hoapexp.regen.objective import Lag, Predicted
    from hoapexp.regen.optimise.phase import PhaseOptimiser

    F = TimeDelayRBF(order=2, n_centres=12, seed=0).fit(phase_runs(n_runs=2, T=200, seed=0))
    gyro = Predicted("gyro", (1.0, 1.0, 1.0))
    base = PhaseOptimiser(eps_theta=0.1, dense_grid=400).setup(F)
    lag = PhaseOptimiser(eps_theta=0.1, dense_grid=400, terms=[gyro, Lag(0.3, steps=4.0)]).setup(
        F, rollout_step=0.05)
    assert lag.reads == ("reference",) and lag.n_extra == 1 and base.n_extra == 0
    g = np.random.default_rng(1).normal(scale=0.2, size=6)
    th = 1.0 + np.linspace(0.001, 0.1, 7)
    want = base.objective(g, [1.0], th) + 0.3 * ((1.04 - th) / 0.2) ** 2
    np.testing.assert_allclose(lag.objective(g, [1.0], th, extra=[1.04]), want, rtol=1e-12, atol=1e-14)
    theta, info = lag.step(g, [1.0], extra=[1.04])
    assert info["objective"] <= lag.dense_search(g, [1.0], extra=[1.04])[1] + 1e-9
    with pytest.raises(DataError, match="extra"):
        lag.step(g, [1.0])
    # a heavy lag cost: the policy's phases are the plain replay's (the reference stays in the interval)
    heavy = PhaseOptimiser(eps_theta=0.1, dense_grid=400, terms=[gyro, Lag(1e4, steps=1.0)]).setup(
        F, rollout_step=0.05)
    pol = PhasePolicy(heavy, reference_step=0.05)
    pol.reset(2.0)
    for k in range(5):
        theta, _, _ = pol.command(g, k)
        assert theta == pytest.approx(2.0 + (k + 1) * 0.05, abs=1e-4)
    with pytest.raises(ConfigError, match="weight"):
        Lag(-1.0)
    with pytest.raises(ConfigError, match="reference_step"):
        PhasePolicy(heavy)  # no schedule to lag behind


def test_rate_change_reads_the_last_step_from_the_history_or_the_policy():
    """RateChange on an F of order 2 (no theta_{t-2} in its history): the policy passes the last step as the
    per-step value ``prev_step``; on order 3 the optimiser reads it from its own history; both give
    Gamma + weight ((step_t - step_{t-1}) / nominal)^2."""
    from hoapexp.regen.control.optimised import PhasePolicy
    from hoapexp.regen.model.rbf import TimeDelayRBF
    from hoapexp.regen.model.synthetic import phase_runs
    from hoapexp.regen.objective import Predicted, RateChange
    from hoapexp.regen.optimise.phase import PhaseOptimiser

    gyro = Predicted("gyro", (1.0, 1.0, 1.0))
    g2 = np.random.default_rng(1).normal(scale=0.2, size=6)
    F2 = TimeDelayRBF(order=2, n_centres=12, seed=0).fit(phase_runs(n_runs=2, T=200, seed=0))
    two = PhaseOptimiser(eps_theta=0.1, terms=[gyro, RateChange(0.5)]).setup(F2, rollout_step=0.05)
    assert two.reads == ("prev_step",)
    th = 1.0 + np.linspace(0.001, 0.1, 5)
    base = PhaseOptimiser(eps_theta=0.1).setup(F2)
    want = base.objective(g2, [1.0], th) + 0.5 * (((th - 1.0) - 0.03) / 0.05) ** 2
    np.testing.assert_allclose(two.objective(g2, [1.0], th, extra=[0.03]), want, rtol=1e-12, atol=1e-14)
    pol = PhasePolicy(two, reference_step=0.05)
    pol.reset(1.0)
    t1 = pol.command(g2, 0)[0]
    assert pol.last_step == pytest.approx(t1 - 1.0)
    F3 = TimeDelayRBF(order=3, n_centres=12, seed=0).fit(phase_runs(n_runs=2, T=200, seed=0))
    three = PhaseOptimiser(eps_theta=0.1, terms=[gyro, RateChange(0.5)]).setup(F3, rollout_step=0.05)
    assert three.reads == ()
    g3 = np.random.default_rng(2).normal(scale=0.2, size=9)
    base3 = PhaseOptimiser(eps_theta=0.1).setup(F3)
    want3 = base3.objective(g3, [1.0, 0.97], th) + 0.5 * (((th - 1.0) - 0.03) / 0.05) ** 2
    np.testing.assert_allclose(three.objective(g3, [1.0, 0.97], th), want3, rtol=1e-12, atol=1e-14)


def test_lag_integral_works_off_a_steady_lag():
    """A lag term's integral_steps N: the reference runs ahead of the plain schedule by the summed lag / N (at
    most the term's steps x the nominal step), so an optimiser that holds a steady lag with the proportional
    pull alone is pulled on."""
    from hoapexp.regen.control.optimised import PhasePolicy
    from hoapexp.regen.objective import Lag

    class Slow:
        """Each step takes 0.9 of the way from theta_{t-1} to the reference (a steady lag under a pure
        proportional pull); records the references it was given."""

        order_, sensors_, reads = 2, ("gyro",), ("reference",)

        def __init__(self, integral_steps=0.0):
            self.refs = []
            lag = Lag(1.0, steps=4.0, integral_steps=integral_steps)  # at most 4 x 0.05 = 0.2 ahead
            self.objective_ = type("O", (), {"lag": lambda _: lag})()

        def step(self, g, theta_hist, extra):
            self.refs.append(extra[0])
            return theta_hist[0] + 0.9 * (extra[0] - theta_hist[0]), {"objective": 0.0}

    step = 0.05
    lags = {}
    for n in (0.0, 20.0):
        opt = Slow(n)
        pol = PhasePolicy(opt, reference_step=step)
        pol.reset(1.0)
        for k in range(300):
            theta, _, _ = pol.command(np.zeros(6), k)
        lags[n] = 1.0 + 300 * step - theta
        if n == 0:
            np.testing.assert_allclose(opt.refs, 1.0 + step * np.arange(1, 301))  # the plain schedule
            assert pol.reference_bias == [0.0] * 300
        else:
            assert 0 < max(pol.reference_bias) <= 0.2
    assert lags[0.0] == pytest.approx(0.1 * step / 0.9, rel=1e-6)  # the proportional pull's steady lag
    assert abs(lags[20.0]) < 1e-3 * lags[0.0]  # worked off
    # anti-windup: an optimiser that cannot move at all drives the bias to the limit, not beyond
    stuck = Slow(5.0)
    stuck.step = lambda g, th, extra: (stuck.refs.append(extra[0]) or th[0], {"objective": 0.0})
    pol = PhasePolicy(stuck, reference_step=step)
    pol.reset(0.0)
    for k in range(50):
        pol.command(np.zeros(6), k)
    assert max(pol.reference_bias) == pytest.approx(0.2)
    with pytest.raises(ConfigError, match="integral_steps"):
        Lag(1.0, integral_steps=-1)


def test_simulator_lookahead_predicts_what_the_run_records(replay):
    """The perfect-predictor reference: its one-step prediction for the chosen candidate is the gyro the run
    then records (same state, same command ramp, deterministic MuJoCo), and it does choose."""
    from hoapexp.regen.control.execute import run_policy
    from hoapexp.regen.control.lookahead import SimulatorLookahead

    sim, rp = replay
    step = rp.phase_rate * 0.01
    pol = SimulatorLookahead(sim, rp, step, lo=0.5, hi=1.5, n_candidates=3, horizon=2)
    run = run_policy(sim, rp, pol, 0.3, "lookahead", blend_s=0.2)
    n_blend = 20
    rec = run.recording.gyro
    pred = np.array(pol.predicted_)
    assert pred.shape == (30, 3)
    # the reading taken after walking step k is stored at the start of step k + 1
    np.testing.assert_allclose(pred[:-1], rec[n_blend + 1 : n_blend + 30], rtol=0, atol=1e-12)
    steps = np.diff(run.extras["theta"][n_blend - 1 :]) / step
    np.testing.assert_allclose(steps, pol.chosen_, atol=1e-9)
    assert set(np.round(pol.chosen_, 9)) <= {0.5, 1.0, 1.5}
    assert len(set(np.round(pol.chosen_, 9))) > 1  # it does choose, not just take one candidate
    # a heavy lag cost holds it to the plain replay's schedule: every step the nominal one
    held = SimulatorLookahead(sim, rp, step, lo=0.5, hi=1.5, n_candidates=3, horizon=2, lag_cost=1e6)
    run_policy(sim, rp, held, 0.1, "lookahead_lag", blend_s=0.2)
    assert held.chosen_ == [1.0] * 10
    with pytest.raises(ConfigError):
        SimulatorLookahead(sim, rp, step, horizon=0)
    # lambda_steps (2, 2, 1): the yaw weight counts on the first simulated reading only
    sim.reset()
    one = SimulatorLookahead(sim, rp, step, horizon=2, lambdas=(0.0, 0.0, 1.0), lambda_steps=(2, 2, 1))
    both = SimulatorLookahead(sim, rp, step, horizon=2, lambdas=(0.0, 0.0, 1.0))
    one.reset(rp.theta0)
    both.reset(rp.theta0)
    tg = rp.targets_from_theta(rp.theta0 + step * np.arange(1, 3))
    (c1, w1), (c2, _) = one._score(tg), both._score(tg)
    assert c1 == pytest.approx(w1[2] ** 2, rel=1e-12) and c2 > c1
    with pytest.raises(ConfigError, match="lambda_steps"):
        SimulatorLookahead(sim, rp, step, horizon=2, lambda_steps=(2, 2, 3))


def test_simulator_lookahead_in_the_tube(replay):
    """With a tube the candidates leave the curve (|offset| <= r); the gyro predicted is still recorded."""
    from hoapexp.regen.control.execute import run_policy
    from hoapexp.regen.control.lookahead import SimulatorLookahead

    sim, rp = replay
    step = rp.phase_rate * 0.01
    r = 0.1  # latent units; the fixture's curve spans about 10 (a jump of 0.5 at once costs more here)
    pol = SimulatorLookahead(sim, rp, step, lo=0.8, hi=1.2, n_candidates=2, horizon=2, tube_radius=r)
    run = run_policy(sim, rp, pol, 0.2, "lookahead_tube", blend_s=0.2)
    pred, rec = np.array(pol.predicted_), run.recording.gyro
    np.testing.assert_allclose(pred[:-1], rec[21:40], rtol=0, atol=1e-12)
    offs = np.array(pol.offsets_)
    assert np.all(np.linalg.norm(offs, axis=1) <= r + 1e-12)
    assert np.linalg.norm(offs, axis=1).max() > 0.1 * r  # it does move off the curve
    z = run.extras["z"][20:]
    np.testing.assert_allclose(z - rp.z_of_theta(run.extras["theta"][20:]), offs, atol=1e-12)


def test_run_policy_gives_the_policy_its_sensory_state(replay):
    """A policy with sensors [gyro, tilt, acc, angmom] gets (order, 11) states, newest first, equal to what
    the run records (the state at the start of each control step); training_pairs builds the same states.
    The angmom channel is 3 x MuJoCo's subtree angular momentum at the recorded states (what the metrics'
    Pinocchio check compares), and a run without it cannot train an F that needs it."""
    from hoapexp.regen.control.execute import Policy, Run, run_policy, subtree_angmom
    from hoapexp.regen.model.sensors import ANGMOM_SCALE, recording_state
    from hoapexp.regen.study.loop import training_pairs

    sim, rp = replay
    sensors = ("gyro", "tilt", "acc", "angmom")

    class Probe(Policy):
        order = 2

        def __init__(self):
            self.sensors, self.seen = sensors, []

        def reset(self, theta0):
            self.theta = theta0

        def command(self, state_hist, k):
            self.seen.append(np.array(state_hist))
            self.theta += rp.phase_rate * 0.01
            return self.theta, None, {}

    pol = Probe()
    run = run_policy(sim, rp, pol, 0.3, "probe")
    state = recording_state(run.recording, sensors, run.extras["angmom"])
    walk = np.flatnonzero(run.extras["walking"])
    seen = np.array(pol.seen)
    assert seen.shape == (len(walk), 2, 11)
    np.testing.assert_allclose(seen[:, 0], state[walk], atol=1e-12)
    np.testing.assert_allclose(seen[1:, 1], state[walk[:-1]], atol=1e-12)
    assert np.abs(state[walk, 3:5]).max() > 1e-4  # the torso does tilt
    h = subtree_angmom(sim, run.extras["qpos"], run.extras["qvel"])
    np.testing.assert_allclose(state[:, 8:11], ANGMOM_SCALE * h, rtol=1e-9, atol=1e-12)
    assert np.abs(h[walk]).max() > 1e-3  # the body does swing
    (pair,) = training_pairs([run], "theta", sensors)
    assert pair[0].shape[1] == 11
    np.testing.assert_allclose(pair[0], state[walk], atol=1e-12)
    old = Run("old", run.recording, {k: v for k, v in run.extras.items() if k != "angmom"})
    with pytest.raises(DataError, match="angular momentum"):
        training_pairs([old], "theta", sensors)
    assert training_pairs([old], "theta", ("gyro", "tilt"))[0][0].shape[1] == 5


def _bench(name: str):
    import importlib.util

    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_bench_walk_opt_bands(tmp_path, capsys):
    """--bands: each axis's gyro RMS split by frequency, the squares of the bands summing to the RMS the
    metrics report; a sine lands in its own band, with RMS amplitude / sqrt(2)."""
    bench = _bench("bench_walk_opt")
    dt, n = 0.01, 2000
    t = np.arange(n) * dt
    rate = 2 * np.pi / 1.2
    x = np.linspace(0, 1, n)
    rng = np.random.default_rng(0)
    noise = 0.01 * rng.normal(size=n)
    g_base = np.stack([0.2 * np.sin(2 * np.pi * 2.0 * t), 0.1 * np.sin(2 * np.pi * 5.0 * t) + noise,
                       0.05 + 0.1 * np.sin(2 * np.pi * 10.0 * t)], 1)
    g_opt = g_base * [0.5, 1.0, 1.0] + np.stack([x * 0, 0.1 * np.sin(2 * np.pi * 30.0 * t), x * 0], 1)
    step = rate * dt * (1 + 0.1 * np.sin(2 * np.pi * 10.0 * t))  # the optimiser's phase step, 10 Hz
    runs = tmp_path / "r" / "runs"
    runs.mkdir(parents=True)
    walking = np.ones(n + 50, bool)
    walking[:50] = False  # the blend from home: not part of the walk
    for name, g, th in (("baseline", g_base, rate * t), ("phase_iter2", g_opt, np.cumsum(step))):
        pad = lambda a: np.concatenate([np.full((50, *a.shape[1:]), 9.0), a])  # noqa: E731
        np.savez(runs / f"{name}.npz", t=np.arange(n + 50) * dt, walking=walking, fell=False,
                 fall_time=np.nan, gyro=pad(g), theta=pad(th), dt=dt)
    m = {"action": {"phase_rate_rad_s": rate}, "optimisers": {"phase": {"final": {"iteration": 2}}}}
    (tmp_path / "r" / "metrics.json").write_text(json.dumps(m))
    assert bench.main(["--bands", str(tmp_path / "r")]) == 0
    out = capsys.readouterr().out
    rows = {r.split()[0] + " " + r.split()[1]: [float(v) for v in r.split()[2:]]
            for r in out.splitlines() if r[:2] in ("x ", "y ", "z ") or r.startswith("phase step")}
    # bands 0-1.2, 1.2-3, 3-8, 8-20, 20-50 Hz, then all
    np.testing.assert_allclose(rows["x replay"][:5], [0, 0.2 / np.sqrt(2), 0, 0, 0], atol=1e-4)
    assert rows["x ratio"][1] == pytest.approx(0.5, abs=1e-3)
    np.testing.assert_allclose(np.asarray(rows["z replay"])[[0, 3]], [0.05, 0.1 / np.sqrt(2)], atol=1e-4)
    assert rows["y phase"][4] == pytest.approx(0.1 / np.sqrt(2), rel=0.05)  # the added 30 Hz
    for key, g in (("y replay", g_base[:, 1]), ("y phase", g_opt[:, 1])):
        b = np.asarray(rows[key][:5])
        assert np.sqrt(np.sum(b**2)) == pytest.approx(np.sqrt(np.mean(g**2)), rel=1e-3)
        assert rows[key][5] == pytest.approx(np.sqrt(np.mean(g**2)), abs=1e-4)  # the metrics' RMS
    assert rows["phase step"][3] == pytest.approx(0.1 / np.sqrt(2), rel=0.02)  # its 10 Hz fluctuation
    with pytest.raises(SystemExit, match="metrics.json not found"):
        bench.main(["--bands", str(tmp_path / "nothing")])


def test_bench_walk_opt_runs_table(tmp_path, capsys):
    """--runs: one row per folder with the targets it misses, and the mean ratios over the folders."""
    bench = _bench("bench_walk_opt")
    base = {"gyro_rms": [0.2, 0.1, 0.1], "distance_m": 1.0, "angmom_rms": 0.04, "fell": False}

    def metrics(g, dist, L, fell=False):
        return {"baseline": base, "optimisers": {"phase": {"final": {
            "gyro_rms": g, "distance_m": dist, "angmom_rms": L, "fell": fell}}}}

    runs = {"a": metrics([0.1, 0.09, 0.07], 1.01, 0.03), "b": metrics([0.3, 0.11, 0.075], 0.99, 0.05, True)}
    for name, m in runs.items():
        (tmp_path / name).mkdir()
        (tmp_path / name / "metrics.json").write_text(json.dumps(m))
    assert bench.main(["--runs", str(tmp_path / "a"), str(tmp_path / "b")]) == 0
    lines = capsys.readouterr().out.splitlines()
    row_a = next(s for s in lines if s.startswith(str(tmp_path / "a"))).split()
    row_b = next(s for s in lines if s.startswith(str(tmp_path / "b")))
    assert row_a[2:8] == ["0.5000", "0.9000", "0.7000", "1.0100", "0.7500", "6/6"]
    assert "0/6" in row_b
    for missed in ("z<=0.71", "x lower", "y lower", "distance", "no fall", "L lower"):
        assert missed in row_b
    mean = next(s for s in lines if s.startswith("mean of 2")).split()
    np.testing.assert_allclose([float(v) for v in mean[4:9]], [1.0, 1.0, 0.725, 1.0, 1.0])
    held = next(s for s in lines if s.strip().startswith("phase:"))
    assert "z<=0.71 1/2, x lower 1/2" in held and "no fall 1/2, L lower 1/2" in held
    assert not any(s.startswith("note:") for s in lines)  # one replay: no note
    # a run on another replay (another seed's re-timed curve): the table says the walks differ
    other = metrics([0.1, 0.09, 0.07], 1.01, 0.03)
    other["baseline"] = base | {"gyro_rms": [0.25, 0.1, 0.1]}
    (tmp_path / "c").mkdir()
    (tmp_path / "c" / "metrics.json").write_text(json.dumps(other))
    assert bench.main(["--runs", *(str(tmp_path / n) for n in "abc")]) == 0
    out = capsys.readouterr().out
    assert "these runs replay 2 different walks" in out and "regen.seed varies the learning" in out
    assert f"walk 1: {tmp_path / 'a'}, {tmp_path / 'b'}" in out and f"walk 2: {tmp_path / 'c'}" in out
    assert "different package versions" not in out  # none recorded on any: nothing to tell apart
    # a run made under another MuJoCo: the table says so
    other = metrics([0.1, 0.09, 0.07], 1.01, 0.03) | {"versions": {"mujoco": "9.9.9", "casadi": "3.8.2"}}
    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "metrics.json").write_text(json.dumps(other))
    assert bench.main(["--runs", str(tmp_path / "a"), str(tmp_path / "d")]) == 0
    out = capsys.readouterr().out
    assert "different package versions" in out and f"mujoco 9.9.9, casadi 3.8.2: {tmp_path / 'd'}" in out
    assert f"versions not recorded: {tmp_path / 'a'}" in out
    with pytest.raises(SystemExit, match="metrics.json not found"):
        bench.main(["--runs", str(tmp_path / "nothing")])


def test_a_second_identical_run_reuses_the_replay_and_the_runs_without_F(seg_run, tmp_path):
    """The replay and the runs that need no learned F (the plain replays, the exploration) are stages of the
    cache: a second identical run reuses each (metrics.json's stages say so) and drives the same walks; a
    run of another eps_theta reuses the replay and the plain replay, not the exploration in its interval."""
    from hoapexp.app import run
    from hoapexp.regen.control.execute import Run

    base = ("regen.optimisers=[phase]", "regen.speedup.factors=[2]", "regen.check_every=0",
            f"cache_dir={tmp_path / 'cache'}")

    def stages(m):
        return {e["stage"]: e["status"] for e in m["stages"] if e["stage"].startswith("walk_")}

    first = stages(run(_cfg(seg_run[0], *base), tmp_path / "a"))
    names = {"walk_replay", "walk_run baseline", "walk_run explore0", "walk_run baseline_x2",
             "walk_run explore_x2_phase_0"}
    assert first == dict.fromkeys(names, "computed")
    assert stages(run(_cfg(seg_run[0], *base), tmp_path / "b")) == dict.fromkeys(names, "reused")
    for name in ("explore0", "phase_iter1", "phase_x2_iter1"):
        a, b = (Run.load(tmp_path / d / "runs" / f"{name}.npz") for d in ("a", "b"))
        assert np.array_equal(a.recording.gyro, b.recording.gyro) and np.array_equal(a.extras["theta"],
                                                                                     b.extras["theta"])
    other = stages(run(_cfg(seg_run[0], *base, "optimisers.phase.eps_theta=0.03"), tmp_path / "c"))
    assert other["walk_replay"] == other["walk_run baseline"] == other["walk_run baseline_x2"] == "reused"
    assert other["walk_run explore0"] == other["walk_run explore_x2_phase_0"] == "computed"
    # another learning seed on the same walk: the replay and the plain replays reused, the exploration not
    m = run(_cfg(seg_run[0], *base, "regen.seed=5"), tmp_path / "d")
    seeded = stages(m)
    assert seeded["walk_replay"] == seeded["walk_run baseline"] == seeded["walk_run baseline_x2"] == "reused"
    assert seeded["walk_run explore0"] == "computed"
    assert m["action"]["retime_seed"] == 0 and m["action"]["learning_seed"] == 5


def test_gyro_feedback_offsets_the_chosen_joints():
    from hoapexp.regen.control.stabiliser import GyroFeedback, NoFeedback

    names = ["a", "b", "c", "d"]
    fb = GyroFeedback({"b": {"axis": "roll", "gain": 0.5}, "d": {"axis": "yaw", "gain": -2.0}}).bind(names)
    np.testing.assert_allclose(fb.offset([0.2, 9.0, 0.1]), [0.0, 0.1, 0.0, -0.2])
    assert fb.active and not NoFeedback().active
    with pytest.raises(ConfigError, match="gains.e"):
        GyroFeedback({"e": {"axis": "roll", "gain": 1.0}}).bind(names)
    with pytest.raises(ConfigError, match="gains.b"):
        GyroFeedback({"b": {"axis": "sideways", "gain": 1.0}})
    with pytest.raises(ConfigError, match="gains"):
        GyroFeedback({})
    # the heading error turns the hip yaws back: added to the same joints' gyro feedback
    # a leg role stands for its joint on both legs
    both = GyroFeedback({"hip_yaw": {"axis": "yaw", "gain": 1.0}}).bind(names, {"hip_yaw": ["b", "d"]})
    np.testing.assert_allclose(both.offset(np.array([0.0, 0.0, 0.5])), [0.0, 0.5, 0.0, 0.5])
    assert both.describe() == {"b": [2, 1.0], "d": [2, 1.0]}
    held = GyroFeedback({"d": {"axis": "yaw", "gain": -2.0}}, heading={"c": 0.5, "d": 0.5}).bind(names)
    np.testing.assert_allclose(held.offset([0.2, 9.0, 0.1], 0.4), [0.0, 0.0, 0.2, -0.2 + 0.2])
    np.testing.assert_allclose(held.offset([0.2, 9.0, 0.1]), [0.0, 0.0, 0.0, -0.2])
    assert held.describe()["heading"] == {"c": 0.5, "d": 0.5}
    with pytest.raises(ConfigError, match="heading.e"):
        GyroFeedback({"d": {"axis": "yaw", "gain": 1.0}}, heading={"e": 0.5}).bind(names)
    with pytest.raises(ConfigError, match="heading.c"):
        GyroFeedback({"d": {"axis": "yaw", "gain": 1.0}}, heading={"c": "much"})


def test_walk_opt_with_the_stabiliser_as_a_peer_and_under_the_optimisers(seg_run, tmp_path):
    """stabiliser=gyro_feedback: the study runs the stabilised replay beside the optimisers, at 1x and at
    each faster gait, every walk judged by its speed against the 1x replay's; with
    regen.stabilise_optimisers the optimisers' walks and their F's exploration carry it too."""
    from hoapexp.app import run
    from hoapexp.regen.control.execute import Run

    opts = ("stabiliser=gyro_feedback", "regen.optimisers=[phase]", "regen.check_every=0")
    m = run(_cfg(seg_run[0], *opts), tmp_path / "peer")
    st = m["stabilised"]
    assert len(st["gyro_rms_ratio"]) == 3 and not st["under_optimisers"]
    assert st["stabiliser"]["lleg_joint_6"] == [0, 0.07]
    x3 = m["speedups"]["x3"]
    assert set(x3) == {"baseline", "stabilised", "phase"}
    b = m["baseline"]
    way = np.array([b["distance_m"], b["lateral_drift_m"]]) / np.hypot(b["distance_m"], b["lateral_drift_m"])
    v1 = b["distance_m"] / b["walked_s"] / way[0]  # the 1x replay's speed along its own travel
    for f in x3.values():  # each walk's speed along the 1x replay's travel, over the 1x replay's
        along = np.array([f["distance_m"], f["lateral_drift_m"]]) @ way / f["walked_s"]
        assert f["speed_ratio"] == pytest.approx(along / v1)
    plain = Run.load(tmp_path / "peer" / "runs" / "baseline.npz")
    fed = Run.load(tmp_path / "peer" / "runs" / "stabilised.npz")
    assert not np.array_equal(plain.recording.q_cmd, fed.recording.q_cmd)
    np.testing.assert_array_equal(plain.extras["theta"], fed.extras["theta"])  # the same schedule
    under = run(_cfg(seg_run[0], *opts, "regen.stabilise_optimisers=true"), tmp_path / "under")
    assert under["stabilised"]["under_optimisers"]
    a, b = (Run.load(tmp_path / d / "runs" / "explore0.npz") for d in ("peer", "under"))
    np.testing.assert_array_equal(a.extras["theta"], b.extras["theta"])
    assert not np.array_equal(a.recording.q_cmd, b.recording.q_cmd)
    with pytest.raises(ConfigError, match="regen.stabilise_optimisers"):
        run(_cfg(seg_run[0], "regen.stabilise_optimisers=true"), tmp_path / "none")


def test_bench_walk_opt_conditions_and_speed_targets(tmp_path, capsys):
    """--conditions: a sweep folder's jobs named by their +condition, each optimiser's 1x targets counted
    over them, the stabilised peer and the x3 speed targets (judged by speed against the 1x replay's)."""
    bench = _bench("bench_walk_opt")
    base = {"gyro_rms": [0.2, 0.1, 0.1], "distance_m": 1.0, "angmom_rms": 0.04, "fell": False,
            "speed_m_s": 0.05}

    def walk(g, speed=0.05, fell=False):
        return {"gyro_rms": g, "gyro_rms_ratio": [a / b for a, b in zip(g, base["gyro_rms"], strict=True)],
                "distance_m": 1.01, "angmom_rms": 0.03, "fell": fell, "speed_m_s": speed,
                "heading_drift_deg": 2.0}

    def metrics(g, fast):
        return {"baseline": base, "optimisers": {"latent3d": {"final": walk(g)}},
                "stabilised": walk([0.12, 0.06, 0.05]),
                "speedups": {"x3": {"baseline": walk([1, 1, 1], 0.07, True),
                                    "latent3d": walk([1, 1, 1], fast)}}}

    for i, (name, m) in enumerate({"seed0": metrics([0.1, 0.05, 0.04], 0.11),
                                   "period_050": metrics([0.15, 0.09, 0.09], 0.06)}.items()):
        job = tmp_path / str(i)
        (job / ".hydra").mkdir(parents=True)
        (job / ".hydra" / "overrides.yaml").write_text(f"- +condition={name}\n")
        (job / "metrics.json").write_text(json.dumps(m))
    assert bench.main(["--conditions", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "seed0" in out and "period_050" in out
    assert "latent3d: every 1x target on 1 of 2 runs" in out
    assert "ahead of the stabilised replay on every axis on 1 of 2 runs" in out
    assert "x3: latent3d >= 2.0x, up and straight: on the default walk, on 1 of 1 learning seeds" in out
    assert "on 1 of 2 conditions" in out
    assert bench.speed_targets(metrics([0.1, 0.05, 0.04], 0.099))["x3"]["latent3d"]["speed"] is False  # 1.98x
    turned = metrics([0.1, 0.05, 0.04], 0.11)
    turned["speedups"]["x3"]["latent3d"]["heading_drift_deg"] = 20.0
    assert bench.speed_targets(turned)["x3"]["latent3d"] == {"speed": False, "peers": False}


def test_followable_speed_and_the_faster_gaits_schedule():
    """The followable factor is the joint speed limit over the replay's peak servo target rate; a faster
    gait's lag schedule runs at the smaller of its factor and that one (never below 1x)."""
    from types import SimpleNamespace

    from hoapexp.regen.replay.limits import followable_speed
    from hoapexp.regen.study.plan import gait
    from hoapexp.regen.study.settings import Regen

    fake = SimpleNamespace(phase_rate=2.0, targets_from_theta=lambda th: np.stack([0.5 * np.sin(th),
                                                                                   0.1 * np.cos(th)], 1))
    assert followable_speed(fake, 5.0) == pytest.approx(5.0, rel=1e-5)  # peak 0.5 x 2 rad/s
    s = Regen()
    one, fast, slow = gait(s, 5.0), gait(s, 5.0, 3.0, followable=1.5), gait(s, 5.0, 1.2, followable=1.5)
    assert one.schedule == one.step and fast.step == pytest.approx(3 * one.step)
    assert fast.schedule == pytest.approx(1.5 * one.step) and slow.schedule == pytest.approx(1.2 * one.step)
    assert gait(s, 5.0, 3.0, followable=0.8).schedule == pytest.approx(one.step)


def test_distance_and_speed_along_the_replays_travel():
    """A walk's distance and speed are taken along the way the reference (1x replay) travelled: a side-step's
    sideways, a forward drift of a sideways walk counting nothing."""
    from hoapexp.regen.study.metrics import ratios, speed_ratio, travel_m

    side = {"distance_m": 0.0, "lateral_drift_m": -0.5, "walked_s": 20.0, "gyro_rms": [1, 1, 1],
            "angmom_rms": 1.0}
    run = {"distance_m": 0.3, "lateral_drift_m": -0.55, "walked_s": 10.0, "gyro_rms": [1, 1, 1],
           "angmom_rms": 1.0}
    assert travel_m(run, side) == pytest.approx(0.55) and travel_m(side, side) == pytest.approx(0.5)
    assert ratios(run, side)["distance_ratio"] == pytest.approx(1.1)
    assert speed_ratio(run, side) == pytest.approx(2.2)  # 0.055 m/s against 0.025 m/s
    forward = {"distance_m": 1.0, "lateral_drift_m": 0.0, "walked_s": 20.0}
    assert travel_m(run, forward) == pytest.approx(0.3)

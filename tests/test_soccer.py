"""The simulated soccer session data source: contract, determinism, cache, config errors, full bounds."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from hoapexp.data.recording import Recording
from hoapexp.data.soccer import DEFAULT_BEHAVIOURS, SoccerSession
from hoapexp.errors import ConfigError, DataError
from hoapexp.sim.simulator import Simulator

CHECK = Path(__file__).resolve().parents[2] / "shared" / "checks" / "check_recording.py"
KEYS = "t q q_cmd gyro acc base_pos base_quat foot_force labels label_names joint_names dt".split()


@pytest.fixture(scope="module")
def short(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    s = SoccerSession(steps_per_behaviour=2, cache_dir=cache, progress=False, noise_std={"gyro": 0.01})
    return s, s.load(), cache


def test_short_session_contract(short, tmp_path):
    s, rec, _ = short
    assert not s.from_cache_ and s.cache_path_.is_file() and not s.fell_
    T = rec.n_samples
    assert rec.dt == pytest.approx(0.01) and T > 500
    assert rec.q.shape == rec.q_cmd.shape == (T, 25)
    for name, w in (("gyro", 3), ("acc", 3), ("base_pos", 3), ("base_quat", 4), ("foot_force", 2)):
        assert getattr(rec, name).shape == (T, w)
    assert rec.label_names == ["walk", "turn_right", "turn_left", "side_step_right", "side_step_left", "kick"]
    assert rec.joint_names[0] == "body_joint_1" and rec.joint_names[-1] == "head_joint_2"
    # behaviours in the papers' order; the two walks share label 0
    order = [lab for _, _, lab in rec.segments_from_labels()]
    assert [rec.label_names[i] for i in order] == list(DEFAULT_BEHAVIOURS)
    np.testing.assert_allclose(np.linalg.norm(rec.base_quat, axis=1), 1, atol=1e-9)
    assert np.abs(rec.acc.mean(axis=0)[2] - 9.81) < 0.5  # the accelerometer feels gravity
    with np.load(rec.save(tmp_path / "recording.npz")) as z:
        assert set(KEYS) <= set(z.files)
    again = Recording.load(tmp_path / "recording.npz")
    np.testing.assert_array_equal(again.q, rec.q)


def test_same_config_twice_is_identical_and_cached(short):
    s, rec, cache = short
    s2 = SoccerSession(steps_per_behaviour=2, cache_dir=cache, progress=False, noise_std={"gyro": 0.01})
    rec2 = s2.load()
    assert s2.from_cache_ and s2.cache_path_ == s.cache_path_
    for k in ("q", "gyro", "base_pos", "labels"):
        np.testing.assert_array_equal(getattr(rec2, k), getattr(rec, k))
    # a fresh simulation (no cache) gives the same arrays too: MuJoCo and the noise seed are deterministic
    fresh = SoccerSession(
        steps_per_behaviour=2, cache_dir="", progress=False, noise_std={"gyro": 0.01}
    ).load()
    np.testing.assert_array_equal(fresh.q, rec.q)
    np.testing.assert_array_equal(fresh.gyro, rec.gyro)
    # another seed changes the noise only
    other = SoccerSession(
        steps_per_behaviour=2, cache_dir=cache, progress=False, noise_std={"gyro": 0.01}, seed=1
    )
    assert other.cache_key() != s.cache_key()
    # another MuJoCo simulates another session: its cache is not reused
    import mujoco

    key, version = s.cache_key(), mujoco.__version__
    try:
        mujoco.__version__ = version + ".other"
        assert s.cache_key() != key
    finally:
        mujoco.__version__ = version
    assert s.cache_key() == key


def test_damaged_cache_is_regenerated(tmp_path):
    s = SoccerSession(behaviours=["kick"], steps_per_behaviour=1, cache_dir=tmp_path, progress=False)
    s.cache_path().write_bytes(b"not an npz")
    rec = s.load()
    assert not s.from_cache_ and rec.n_samples > 100
    assert SoccerSession(
        behaviours=["kick"], steps_per_behaviour=1, cache_dir=tmp_path, progress=False
    ).load()


@pytest.mark.parametrize(
    "kw, key",
    [
        ({"behaviours": ["walk", "moonwalk"]}, "behaviours"),
        ({"behaviours": []}, "behaviours"),
        ({"steps_per_behaviour": 0}, "steps_per_behaviour"),
        ({"steps_per_behaviour": 2.5}, "steps_per_behaviour"),
        ({"rate_hz": 0}, "rate_hz"),
        ({"rate_hz": -100}, "rate_hz"),
        ({"rate_hz": 333}, "rate_hz"),
        ({"noise_std": -1.0}, "noise_std"),
        ({"noise_std": {"joints": 0.1}}, "noise_std.joints"),
        ({"robot": "nao"}, "robot"),
        ({"step_period": 0.05}, "step_period"),
        ({"kick_foot": "middle"}, "kick_foot"),
        ({"step_length": "long"}, "step_length"),
        ({"seed": True}, "seed"),
        ({"lift": 0.01}, "lift"),
        ({"knee_bend": 0.1}, "knee_bend"),
        ({"behaviours": "walk"}, "behaviours"),
    ],
)
def test_bad_config_raises_config_error(kw, key, tmp_path):
    with pytest.raises(ConfigError) as e:
        SoccerSession(cache_dir=tmp_path, progress=False, **kw).load()
    assert e.value.key == key
    assert not list(tmp_path.iterdir())  # nothing half-written


def test_a_fall_is_an_error_unless_allowed(tmp_path):
    # long, fast steps on almost straight knees: measured to fall after about 4 s
    kw = dict(
        behaviours=["walk"],
        steps_per_behaviour=6,
        step_length=0.06,
        step_period=0.25,
        double_support_ratio=0.05,
        knee_bend=0.3,
        cache_dir=tmp_path,
        progress=False,
    )
    with pytest.raises(DataError, match="fell"):
        SoccerSession(**kw).load()
    assert not list(tmp_path.iterdir())
    s = SoccerSession(allow_fall=True, **kw)
    rec = s.load()
    assert s.fell_ and rec.base_pos[:, 2].min() < 0.7 * rec.base_pos[0, 2]


def _yaw(quat: np.ndarray) -> np.ndarray:
    w, x, y, z = quat.T
    return np.unwrap(np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z)))


def _kick_reach(rec: Recording) -> float:
    """How far (m) the kicking (right) sole gets ahead of the support sole during the kick."""
    k = rec.label_names.index("kick")
    idx = np.flatnonzero(rec.labels == k)
    part = rec.slice(idx[0], idx[-1] + 1)
    feet = Simulator("hoap2").foot_positions(part)
    w, x, y, z = part.base_quat.T
    yaw = np.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    d = feet[:, 1, :2] - feet[:, 0, :2]
    return float((np.cos(yaw) * d[:, 0] + np.sin(yaw) * d[:, 1]).max())


@pytest.mark.slow
def test_default_session_meets_the_behaviour_bounds(tmp_path):
    s = SoccerSession(cache_dir=tmp_path, progress=False)
    rec = s.load()
    assert not s.fell_
    path = rec.save(tmp_path / "recording.npz")
    if CHECK.is_file():  # the shared checker of the session contract
        out = subprocess.run([sys.executable, str(CHECK), str(path)], capture_output=True, text=True)
        assert out.returncode == 0, out.stdout + out.stderr
    # the same bounds here, so the test stands without ../shared
    assert rec.base_pos[:, 2].min() > 0.7 * rec.base_pos[0, 2]
    yaw = _yaw(rec.base_quat)
    for a, b, k in rec.segments_from_labels():
        name, b = rec.label_names[k], b - 1
        d = rec.base_pos[b, :2] - rec.base_pos[a, :2]
        c, s_ = np.cos(yaw[a]), np.sin(yaw[a])
        fwd, lat, turn = c * d[0] + s_ * d[1], -s_ * d[0] + c * d[1], np.degrees(yaw[b] - yaw[a])
        sign = -1 if name.endswith("right") else 1
        if name == "walk":
            assert fwd >= 0.03 * (b - a) * rec.dt and abs(turn) < 15, (name, fwd, turn)
        elif name.startswith("turn"):
            assert sign * turn >= 60, (name, turn)
        elif name.startswith("side"):
            assert sign * lat >= 0.15 and abs(fwd) < 0.1, (name, lat, fwd)
    assert _kick_reach(rec) >= 0.05

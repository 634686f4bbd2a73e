"""Preprocessing of human motion capture: root left out, units, wraps, angle features, the ACA joints."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError
from hoapexp.reduce.preprocess import ACA_JOINTS, Preprocessor

T, RATE = 300, 60.0


def _mocap(unit: str = "rad", wrap: bool = False) -> Recording:
    """A CMU-like recording: root (6), lfemur rx/ry/rz, ltibia rx, lfingers rx, in ``unit``."""
    t = np.arange(T) / RATE
    ph = 2 * np.pi * t
    root = np.stack([t, 0 * t + 1, 2 * t, 0.1 * np.sin(ph), 3.0 + 0.2 * t, 0.0 * t + 0.3], 1)
    femur = np.stack([0.5 * np.sin(ph), 0.2 * np.cos(ph), 0.1 * np.sin(2 * ph)], 1)
    tibia = (0.8 + 0.4 * np.sin(ph + 1))[:, None]
    fingers = (0.05 * np.sin(3 * ph))[:, None]
    q = np.concatenate([root, femur, tibia, fingers], 1)
    if wrap:  # a heading near +-pi that wraps: a jump of nearly a full turn, not a motion
        q[:, 5] = np.angle(np.exp(1j * (np.pi - 0.05 + 0.2 * np.sin(ph))))
        q[:, 8] = np.angle(np.exp(1j * (np.pi - 0.05 + 0.2 * np.sin(ph))))  # lfemur_rz wraps too
    if unit == "deg":
        q = np.degrees(q)
    names = ["root_tx", "root_ty", "root_tz", "root_rx", "root_ry", "root_rz", "lfemur_rx", "lfemur_ry",
             "lfemur_rz", "ltibia_rx", "lfingers_rx"]
    return Recording(t=t, q=q, joint_names=names, dt=1 / RATE, angle_unit=unit, source="mem")


def test_root_left_out_centred_in_radians():
    pre = Preprocessor(exclude=["root_*"], scale="none").fit(_mocap())
    assert pre.channels_ == ["lfemur_rx", "lfemur_ry", "lfemur_rz", "ltibia_rx", "lfingers_rx"]
    X = pre.transform(_mocap())
    np.testing.assert_allclose(X.mean(0), 0, atol=1e-12)
    # not rescaled: the finger's small wiggle stays small beside the knee's swing
    assert X[:, 4].std() < 0.2 * X[:, 3].std()


def test_degrees_give_the_same_features_as_radians():
    a = Preprocessor(exclude=["root_*"], scale="none").fit(_mocap("rad"))
    b = Preprocessor(exclude=["root_*"], scale="none").fit(_mocap("deg"))
    assert b.unit_ == "deg" and b.unit_scale_ == pytest.approx(np.pi / 180)
    np.testing.assert_allclose(b.transform(_mocap("deg")), a.transform(_mocap("rad")), atol=1e-12)
    # and back in the recording's own unit
    np.testing.assert_allclose(b.inverse_transform(b.transform(_mocap("deg"))), _mocap("deg").q[:, 6:],
                               atol=1e-9)


def test_a_wrap_at_half_a_turn_is_no_jump():
    rec = _mocap(wrap=True)
    raw = Preprocessor(exclude=["root_*"], scale="none", unwrap=False).fit(rec).transform(rec)
    pre = Preprocessor(exclude=["root_*"], scale="none", unwrap=True).fit(rec)
    X = pre.transform(rec)
    assert pre.unwrapped_ == ["lfemur_rz"]
    assert np.abs(np.diff(raw[:, 2])).max() > 6.0  # the wrap: almost a full turn in one sample
    assert np.abs(np.diff(X[:, 2])).max() < 0.1
    # sin/cos features see no jump either, with or without unwrapping
    sc = Preprocessor(exclude=["root_*"], scale="none", features="sincos").fit(rec)
    F = sc.transform(rec)
    assert sc.feature_names_[:2] == ["sin_lfemur_rx", "sin_lfemur_ry"]
    assert len(sc.feature_names_) == F.shape[1] == 10
    assert np.abs(np.diff(F, axis=0)).max() < 0.1
    assert not sc.invertible
    with pytest.raises(DataError, match="do not map back"):
        sc.inverse_transform(F)


def test_quat_log_is_each_bone_rotation_vector():
    rec = _mocap()
    pre = Preprocessor(exclude=["root_*"], scale="none", features="quat_log").fit(rec)
    assert pre.feature_names_ == ["lfemur_logx", "lfemur_logy", "lfemur_logz", "ltibia_logx", "ltibia_logy",
                                  "ltibia_logz", "lfingers_logx", "lfingers_logy", "lfingers_logz"]
    X = pre.transform(rec) + pre.mean_
    expect = Rotation.from_euler("xyz", rec.q[:, 6:9]).as_rotvec()
    np.testing.assert_allclose(X[:, :3], expect, atol=1e-12)
    # a bone with one dof: a rotation about its own axis
    np.testing.assert_allclose(X[:, 3], rec.q[:, 9], atol=1e-12)
    np.testing.assert_allclose(X[:, 4:6], 0, atol=1e-12)


def test_aca_joints_keep_their_bones_only():
    pre = Preprocessor(exclude=["root_*"], joints=list(ACA_JOINTS)).fit(_mocap())
    assert pre.channels_ == ["lfemur_rx", "lfemur_ry", "lfemur_rz", "ltibia_rx"]  # no fingers
    # channels without bone names (a robot's, a plain CSV's) are all kept
    q = np.random.default_rng(0).normal(size=(50, 3))
    rec = Recording(t=np.arange(50) / 10, q=q, joint_names=["a", "b", "c"], dt=0.1)
    assert Preprocessor(joints=list(ACA_JOINTS)).fit(rec).channels_ == ["a", "b", "c"]


def test_bad_settings_and_data_are_one_line():
    with pytest.raises(ConfigError, match="preprocess.features"):
        Preprocessor(features="euler").fit(_mocap())
    with pytest.raises(ConfigError, match="preprocess.scale"):
        Preprocessor(scale="minmax").fit(_mocap())
    with pytest.raises(ConfigError, match="preprocess.exclude"):
        Preprocessor(exclude="root_*").fit(_mocap())
    with pytest.raises(DataError, match="no channels selected"):
        Preprocessor(exclude=["*"]).fit(_mocap())
    rec = _mocap()
    rec.q[10, 7] = np.nan
    with pytest.raises(DataError, match="NaN or infinite values in 'lfemur_ry' \\(first at sample 10\\)"):
        Preprocessor(exclude=["root_*"]).fit(rec)

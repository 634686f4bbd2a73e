"""File data sources: every format round-trips into the same Recording; every bad input is one DataError."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from hoapexp.data.checks import (
    check_no_constant_channels,
    check_segmentable,
    constant_channels,
    drop_constant_channels,
)
from hoapexp.data.files import FileSource, read_labels_csv, write_csv_recording, write_labels_csv
from hoapexp.data.recording import Recording
from hoapexp.errors import ConfigError, DataError
from hoapexp.robot.registry import get_robot

HOAP2 = get_robot("hoap2")


def _recording(T: int = 200, J: int = 4, rate: float = 50.0, seed: int = 0, labelled: bool = True,
               names: list[str] | None = None) -> Recording:
    rng = np.random.default_rng(seed)
    q = np.cumsum(rng.normal(0, 0.05, (T, J)), axis=0)
    labels = names_ = None
    if labelled:
        labels = np.repeat([0, 1, -1, 2, 0], T // 5).astype(np.int64)
        names_ = ["walk", "turn", "kick"]
    return Recording(t=np.arange(T) / rate, q=q, joint_names=names or [f"j{k}" for k in range(J)],
                     dt=1 / rate, labels=labels, label_names=names_, source="mem")


def _same(a: Recording, b: Recording, labels: bool = True) -> None:
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(b.t, a.t, rtol=0, atol=1e-9)
    assert b.joint_names == a.joint_names
    assert b.dt == pytest.approx(a.dt, rel=1e-9)
    if labels:
        np.testing.assert_array_equal(b.labels, a.labels)
        assert b.label_names == a.label_names


# ---------------------------------------------------------------------- round trips
def test_npz_round_trip(tmp_path):
    rec = _recording()
    rec.save(tmp_path / "r.npz")
    _same(rec, FileSource(str(tmp_path / "r.npz")).load())


def test_csv_round_trip_with_time_and_label_names(tmp_path):
    rec = _recording()
    write_csv_recording(rec, tmp_path / "r.csv")
    _same(rec, FileSource(str(tmp_path / "r.csv")).load())


def test_csv_without_time_needs_rate_and_int_labels(tmp_path):
    rec = _recording(labelled=False)
    path = tmp_path / "r.csv"
    lab = np.repeat([0, 1, -1, 1], 50)
    with open(path, "w") as f:
        f.write(",".join(rec.joint_names) + ",label\n")
        for row, k in zip(rec.q, lab, strict=True):
            f.write(",".join(repr(float(v)) for v in row) + f",{k}\n")
    out = FileSource(str(path), rate_hz=50.0).load()
    _same(rec, out, labels=False)
    np.testing.assert_array_equal(out.labels, lab)
    assert out.label_names == ["0", "1"]
    with pytest.raises(DataError, match=r"r\.csv.*rate"):
        FileSource(str(path)).load()


def test_npy_round_trip_with_labels_csv(tmp_path):
    rec = _recording()
    np.save(tmp_path / "r.npy", rec.q)
    write_labels_csv(rec.labels, rec.label_names, tmp_path / "lab.csv")
    out = FileSource(str(tmp_path / "r.npy"), rate_hz=50.0, labels=str(tmp_path / "lab.csv"),
                     channels=rec.joint_names).load()
    _same(rec, out)


def test_channel_selection_orders_columns(tmp_path):
    rec = _recording()
    rec.save(tmp_path / "r.npz")
    out = FileSource(str(tmp_path / "r.npz"), channels=["j2", "j0"]).load()
    np.testing.assert_array_equal(out.q, rec.q[:, [2, 0]])
    with pytest.raises(DataError, match=r"r\.npz.*not in the file: nope"):
        FileSource(str(tmp_path / "r.npz"), channels=["nope"]).load()


def test_robot_channels_named_and_reordered(tmp_path):
    rec = _recording(J=20, labelled=False)
    np.save(tmp_path / "m.npy", rec.q)
    out = FileSource(str(tmp_path / "m.npy"), rate_hz=50, robot="hoap2").load()
    assert out.joint_names == list(HOAP2.motion_joints)
    # a CSV naming the 25 joints in another order comes back in canonical order
    names = list(HOAP2.joints)[::-1]
    rec25 = _recording(J=25, labelled=False, names=names)
    write_csv_recording(rec25, tmp_path / "r25.csv")
    out = FileSource(str(tmp_path / "r25.csv"), robot="hoap2").load()
    assert out.joint_names == list(HOAP2.joints)
    np.testing.assert_allclose(out.q[:, 0], rec25.q[:, names.index("body_joint_1")])


# ---------------------------------------------------------------------- CMU
def test_cmu_86_01_loads_with_labels(shared_dir):
    cmu = shared_dir / "data" / "cmu"
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        rec = FileSource(str(cmu / "86_01.amc"), labels=str(cmu / "86_01.labels.csv")).load()
    assert rec.n_samples == 4579 and rec.rate_hz == pytest.approx(120.0)
    assert rec.q.shape == (4579, 56) and "rfemur_rx" in rec.joint_names
    assert not any(n.startswith("root") for n in rec.joint_names)
    assert rec.base_pos.shape == (4579, 3) and rec.base_quat.shape == (4579, 4)
    np.testing.assert_allclose(np.linalg.norm(rec.base_quat, axis=1), 1.0, atol=1e-9)
    # frame 1 of the file: rfemur -28.3157 7.52234 14.6347 (degrees)
    j = rec.joint_names.index("rfemur_rx")
    np.testing.assert_allclose(rec.q[0, j:j + 3], np.deg2rad([-28.3157, 7.52234, 14.6347]))
    runs = [(a, b, rec.label_names[k]) for a, b, k in rec.segments_from_labels()]
    assert [r[2] for r in runs] == ["walk", "jump", "walk", "punch", "walk", "leg_kick", "punch"]
    assert runs[0][:2] == (0, 550) and runs[-1][:2] == (4065, 4579)
    assert rec.label_names == ["walk", "jump", "punch", "leg_kick"]
    const = constant_channels(rec)
    assert set(const) == {"rclavicle_ry", "rclavicle_rz", "lclavicle_ry", "lclavicle_rz", "rfingers_rx",
                          "lfingers_rx"}
    assert any("never change" in str(w.message) for w in caught)
    dropped, names = drop_constant_channels(rec, warn=False)
    assert dropped.q.shape == (4579, 50) and set(names) == set(const)
    assert np.all(dropped.q.std(axis=0) > 0)


def test_amc_without_skeleton(tmp_path, shared_dir):
    amc = tmp_path / "99_01.amc"
    lines = (shared_dir / "data" / "cmu" / "86_01.amc").read_text().splitlines(keepends=True)
    amc.write_text("".join(lines[:103]))  # 3 whole frames, then a frame cut short
    with pytest.raises(DataError, match=r"99_01\.amc.*no skeleton"):
        FileSource(str(amc)).load()
    asf = str(shared_dir / "data" / "cmu" / "86.asf")
    with pytest.raises(DataError, match=r"99_01\.amc: frame 4 \(line 94\) lacks bone\(s\) rradius, rwrist"):
        FileSource(str(amc), asf=asf).load()
    amc.write_text("".join(lines[:93]))
    assert FileSource(str(amc), asf=asf, on_constant="keep").load().n_samples == 3
    amc.write_text("".join(lines[:20]) + "rclavicle 1.0\n")
    with pytest.raises(DataError, match=r"line 21: bone 'rclavicle' has 1 values, the skeleton gives it 2"):
        FileSource(str(amc), asf=asf).load()


# ---------------------------------------------------------------------- bad input
@pytest.mark.parametrize("kw,key", [
    ({"rate_hz": "fast"}, "data.rate_hz"), ({"rate_hz": True}, "data.rate_hz"),
    ({"rate_hz": 0}, "data.rate_hz"), ({"labels": 5}, "data.labels"), ({"channels": "a"}, "data.channels"),
    ({"channels": ["a", "a"]}, "data.channels"), ({"robot": "nao"}, "data.robot"),
    ({"missing": ["error"]}, "data.missing"),
])
def test_a_bad_argument_is_named_before_the_file_is_read(kw, key, tmp_path):
    with pytest.raises(ConfigError) as e:
        FileSource(str(tmp_path / "not_read.csv"), **kw).load()
    assert e.value.key == key


def test_unknown_extension_lists_supported(tmp_path):
    p = tmp_path / "x.txt"
    p.write_text("a,b\n1,2\n")
    with pytest.raises(DataError, match=r"x\.txt.*unknown file type '\.txt'.*\.npz, \.csv, \.npy, \.amc"):
        FileSource(str(p)).load()


@pytest.mark.parametrize("ext", [".npz", ".csv", ".npy", ".amc"])
def test_missing_and_empty_files(tmp_path, ext):
    with pytest.raises(DataError, match=rf"nothere{ext}: file not found"):
        FileSource(str(tmp_path / f"nothere{ext}"), rate_hz=10).load()
    (tmp_path / f"empty{ext}").write_bytes(b"")
    with pytest.raises(DataError, match=rf"empty{ext}: the file is empty"):
        FileSource(str(tmp_path / f"empty{ext}"), rate_hz=10).load()


def test_csv_header_only(tmp_path):
    (tmp_path / "h.csv").write_text("a,b\n")
    with pytest.raises(DataError, match=r"h\.csv.*no data rows"):
        FileSource(str(tmp_path / "h.csv"), rate_hz=10).load()


def test_nan_and_inf_name_channel_and_row(tmp_path):
    rec = _recording(labelled=False)
    q = rec.q.copy()
    q[17, 2] = np.nan
    q[30, 1] = np.inf
    np.save(tmp_path / "n.npy", q)
    with pytest.raises(DataError, match=r"n\.npy: infinite value in channel 'column 1' at row 30"):
        FileSource(str(tmp_path / "n.npy"), rate_hz=50).load()
    q[30, 1] = 0.0
    np.save(tmp_path / "n.npy", q)
    with pytest.raises(DataError, match=r"n\.npy: 1 NaN or infinite.*'column 2' at row 17"):
        FileSource(str(tmp_path / "n.npy"), rate_hz=50, missing="error").load()
    bad = Recording(t=rec.t, q=q, joint_names=rec.joint_names, dt=rec.dt)
    write_csv_recording(bad, tmp_path / "n.csv")
    with pytest.raises(DataError, match=r"n\.csv: 1 NaN or infinite.*'j2' at row 17"):
        FileSource(str(tmp_path / "n.csv"), missing="error").load()
    bad.save(tmp_path / "n.npz")
    with pytest.raises(DataError, match=r"n\.npz.*NaN or infinite.*'j2'.*sample 17"):
        FileSource(str(tmp_path / "n.npz")).load()


def test_dropped_frames_are_interpolated_with_a_warning(tmp_path):
    rec = _recording(labelled=False)
    q = rec.q.copy()
    q[40:46] = np.nan  # six dropped frames
    q[0, 1] = np.nan  # a first sample missing in one channel
    np.save(tmp_path / "d.npy", q)
    with pytest.warns(UserWarning, match="7 sample"):
        got = FileSource(str(tmp_path / "d.npy"), rate_hz=50).load()
    assert np.isfinite(got.q).all()
    np.testing.assert_allclose(got.q[43], q[39] + (q[46] - q[39]) * 4 / 7)
    assert got.q[0, 1] == q[1, 1]
    write_csv_recording(Recording(t=rec.t, q=q, joint_names=rec.joint_names, dt=rec.dt), tmp_path / "d.csv")
    with pytest.warns(UserWarning, match="7 sample"):
        assert np.isfinite(FileSource(str(tmp_path / "d.csv")).load().q).all()
    q[: len(q) // 2 + 5, 3] = np.nan
    np.save(tmp_path / "h.npy", q)
    with pytest.raises(DataError, match=r"channel 'column 3' is 5\d% missing"):
        FileSource(str(tmp_path / "h.npy"), rate_hz=50).load()


def test_angle_unit_from_the_file(tmp_path):
    rec = _recording(labelled=False)
    np.save(tmp_path / "r.npy", rec.q)
    np.save(tmp_path / "d.npy", np.degrees(rec.q) * 20)
    assert FileSource(str(tmp_path / "r.npy"), rate_hz=50).load().angle_unit == "rad"
    assert FileSource(str(tmp_path / "d.npy"), rate_hz=50).load().angle_unit == "deg"
    assert FileSource(str(tmp_path / "r.npy"), rate_hz=50, angle_unit="deg").load().angle_unit == "deg"
    with pytest.raises(ConfigError, match="angle_unit"):
        FileSource(str(tmp_path / "r.npy"), rate_hz=50, angle_unit="grad").load()


def test_windows_of_one_trial(tmp_path):
    rec = _recording(labelled=False)
    np.save(tmp_path / "86_02.npy", rec.q)
    (tmp_path / "w.csv").write_text("trial,segment,label,window_start,cut,window_end\n86_01,0,walk,5,10,15\n"
                                    "86_02,0,walk,20,25,30\n86_02,1,run,40,38,55\n86_02,2,walk,99,200,99\n")
    got = FileSource(str(tmp_path / "86_02.npy"), rate_hz=50, windows=str(tmp_path / "w.csv")).load()
    assert got.windows == [(20, 25, 30), (38, 38, 55)]  # the last row is the end, not a cut
    assert got.slice(30, 100).windows == [(8, 8, 25)]
    (tmp_path / "x.csv").write_text("start,end\n1,2\n")
    with pytest.raises(DataError, match="window_start, cut, window_end"):
        FileSource(str(tmp_path / "86_02.npy"), rate_hz=50, windows=str(tmp_path / "x.csv")).load()


def test_csv_text_cell(tmp_path):
    (tmp_path / "c.csv").write_text("a,b\n1,2\n3,oops\n")
    with pytest.raises(DataError, match=r"c\.csv: line 3, column 'b': 'oops' is not a number"):
        FileSource(str(tmp_path / "c.csv"), rate_hz=10).load()


def test_channel_count_must_match_robot(tmp_path):
    np.save(tmp_path / "r7.npy", _recording(J=7, labelled=False).q)
    with pytest.raises(DataError, match=r"r7\.npy: 7 channels do not match robot 'hoap2'.*25 joints.*20"):
        FileSource(str(tmp_path / "r7.npy"), rate_hz=50, robot="hoap2").load()
    rec = _recording(J=3, labelled=False, names=["lleg_joint_1", "lleg_joint_2", "elbow"])
    rec.save(tmp_path / "mix.npz")
    with pytest.raises(DataError, match=r"mix\.npz.*not joints of robot 'hoap2': elbow"):
        FileSource(str(tmp_path / "mix.npz"), robot="hoap2").load()


def test_labels_outside_the_recording(tmp_path):
    rec = _recording(T=100, labelled=False)
    rec.save(tmp_path / "r.npz")
    (tmp_path / "lab.csv").write_text("start,end,label\n0,50,a\n50,120,b\n")
    with pytest.raises(DataError, match=r"lab\.csv: line 3: labels outside the recording.*\[50, 120\).*100"):
        FileSource(str(tmp_path / "r.npz"), labels=str(tmp_path / "lab.csv")).load()
    (tmp_path / "ov.csv").write_text("start,end,label\n0,50,a\n40,60,b\n")
    with pytest.raises(DataError, match=r"ov\.csv: line 3.*overlaps"):
        read_labels_csv(str(tmp_path / "ov.csv"), 100)
    (tmp_path / "hd.csv").write_text("from,to,name\n0,50,a\n")
    with pytest.raises(DataError, match=r"hd\.csv.*expected 'start,end,label'"):
        read_labels_csv(str(tmp_path / "hd.csv"), 100)
    lab, names = read_labels_csv(str(tmp_path / "lab.csv"), 200)
    assert names == ["a", "b"]
    assert (lab[:50] == 0).all() and (lab[50:120] == 1).all() and (lab[120:] == -1).all()


def test_too_short_to_segment():
    rec = _recording(T=20, labelled=False)
    assert check_segmentable(rec, 20) is rec
    with pytest.raises(DataError, match=r"mem: too short to segment: 20 samples \(0.40 s\), at least 100"):
        check_segmentable(rec, 100)


def test_constant_channel_named(tmp_path):
    rec = _recording(labelled=False)
    rec.q[:, 1] = 0.25
    rec.save(tmp_path / "k.npz")
    with pytest.raises(DataError, match=r"k\.npz: 1 channel\(s\) never change: j1"):
        FileSource(str(tmp_path / "k.npz"), on_constant="error").load()
    with pytest.warns(UserWarning, match="never change: j1"):
        kept = FileSource(str(tmp_path / "k.npz")).load()
    assert kept.q.shape[1] == 4
    with pytest.warns(UserWarning, match="dropping 1 channel"):
        out = FileSource(str(tmp_path / "k.npz"), on_constant="drop").load()
    assert out.joint_names == ["j0", "j2", "j3"]
    with pytest.raises(DataError, match="never change: j1"):
        check_no_constant_channels(kept)
    all_const = Recording(t=rec.t, q=np.ones((len(rec.t), 2)), joint_names=["a", "b"], dt=rec.dt, source="c")
    with pytest.raises(DataError, match="c: every channel is constant"):
        drop_constant_channels(all_const)


def test_nothing_written_on_error(tmp_path):
    rec = _recording(labelled=False)
    rec.save(tmp_path / "r.npz")
    (tmp_path / "lab.csv").write_text("start,end,label\n0,500,a\n")
    before = sorted(p.name for p in tmp_path.iterdir())
    with pytest.raises(DataError):
        FileSource(str(tmp_path / "r.npz"), labels=str(tmp_path / "lab.csv")).load()
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_relative_path_is_reported_as_found(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DataError, match=f"^{tmp_path}/nosuch.csv: file not found"):
        FileSource("nosuch.csv", rate_hz=100.0).load()
    (tmp_path / "l.csv").write_text("start,end,label\n0,5,a\n")
    _recording(labelled=False).save(tmp_path / "r.npz")
    with pytest.raises(DataError, match=f"^{tmp_path}/nolabels.csv: labels file not found"):
        FileSource("r.npz", labels="nolabels.csv").load()


def test_errors_that_point_at_the_fix(tmp_path):
    """A CSV without a header row, a .npy without a rate: the message says what to add."""
    (tmp_path / "nohead.csv").write_text("-0.3,0.2\n0.1,0.5\n0.2,0.4\n")
    with pytest.raises(DataError, match="first line is numbers, not a header of channel names"):
        FileSource(str(tmp_path / "nohead.csv"), rate_hz=100.0).load()
    np.save(tmp_path / "x.npy", np.random.default_rng(0).normal(size=(50, 3)))
    with pytest.raises(DataError, match=r"x\.npy: the sample rate is unknown \(set data\.rate_hz\)"):
        FileSource(str(tmp_path / "x.npy")).load()


def test_a_constant_channel_is_warned_about_once(tmp_path, shared_dir):
    """Loading and preprocessing a CMU trial with constant channels: one warning, the drop in the log."""
    import warnings as w

    from hoapexp.reduce.preprocess import Preprocessor

    with w.catch_warnings(record=True) as caught:
        w.simplefilter("always")
        rec = FileSource(str(shared_dir / "data" / "cmu" / "86_01.amc")).load()
        Preprocessor(exclude=["root_*"], scale="none").fit(rec)
    notes = [str(c.message) for c in caught if "never change" in str(c.message) or "constant" in
             str(c.message)]
    assert len(notes) == 1, notes

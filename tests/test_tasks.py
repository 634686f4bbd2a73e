"""Every experiment preset run end to end through ``hoapexp.app.run`` on a shrunk config, and the studies."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import numpy as np
import pytest
from omegaconf import OmegaConf

from hoapexp.app import run
from hoapexp.config_check import compose
from hoapexp.data.recording import Recording

# a short session (every behaviour, 4 steps each) and short trainings: the pipeline, not the targets
SMALL = ["progress=false", "data.steps_per_behaviour=4", "reducer.max_iter=150"]


def _rows(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def test_info_task(tmp_path):
    res = run(compose([]), tmp_path)
    info = json.loads((tmp_path / "robot_info.json").read_text())
    assert res["robot"] == info["robot"] == "hoap2"
    assert abs(info["mass_mujoco_kg"] - 7.16) < 0.05
    assert abs(info["mass_mujoco_kg"] - info["mass_pinocchio_kg"]) < 1e-9
    assert 0 <= info["sink_over_hold_mm"] < 5
    assert info["mujoco_warnings"] == 0


def test_soccer_data_preset(tmp_path):
    cfg = compose(["+experiment=soccer_data", *SMALL])
    run(cfg, tmp_path)
    rec = Recording.load(tmp_path / "recording.npz")
    assert rec.q.shape[1] == 25 and rec.gyro.shape == (rec.n_samples, 3)
    kinds = {"walk", "turn_right", "turn_left", "side_step_right", "side_step_left", "kick"}
    assert set(rec.label_names) >= kinds
    for png in ("joints.png", "gyro.png", "base_path.png"):
        assert (tmp_path / png).stat().st_size > 10_000


def test_soccer_seg_preset_writes_every_output(tmp_path):
    # a peer's setting from the command line reaches it: two cuts asked for, three segments
    cfg = compose(["+experiment=soccer_seg", *SMALL, "baselines=[kernel_cpd]", "peers.kernel_cpd.n_bkps=2"])
    metrics = run(cfg, tmp_path)
    for name in ("segments.csv", "segments_before_merge.csv", "latent.npz", "models.npz", "metrics.json",
                 "latent_actions.png", "allocation.png", "distance.png", "before_merge_allocation.png",
                 "before_merge_distance.png"):
        assert (tmp_path / name).exists(), name
    rows = _rows(tmp_path / "segments.csv")
    n = metrics["recording"]["samples"]
    assert int(rows[0]["start"]) == 0 and int(rows[-1]["end"]) == n
    assert all(int(a["end"]) == int(b["start"]) for a, b in zip(rows[:-1], rows[1:], strict=True))
    before = _rows(tmp_path / "segments_before_merge.csv")
    assert len(before) >= len(rows)
    # before merging each segment names its model and the behaviour most of its frames carry
    names = set(metrics["before_merge"]["label_names"])
    assert all(r["kind"] == "cycle" and r["behaviour"] in names for r in before), before
    assert {r["behaviour"] for r in before} == names  # every behaviour, the walk's several segments too
    z = np.load(tmp_path / "latent.npz")
    assert z["Z"].shape == (n, 3) and (z["action"] >= 0).all()
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    for part in ("before_merge", "after_merge"):
        assert 0 <= on_disk[part]["precision"] <= 1 and 0 <= on_disk[part]["recall"] <= 1
    assert list(on_disk["baselines"]) == ["kernel_cpd"]
    assert on_disk["baselines"]["kernel_cpd"]["n_segments"] == 3
    import torch

    assert on_disk["versions"]["torch"] == torch.__version__ and on_disk["versions"]["mujoco"]
    # what regeneration reads back: the action models reproduce the latent curve they were fitted on (each
    # segment without the transitions shared into it)
    from hoapexp.models_io import load_models

    models = load_models(tmp_path / "models.npz")
    assert len(models.actions) == metrics["segmenter"]["n_actions"]
    passage = np.zeros(n, bool)
    for a, b in metrics["segmenter"]["transitions"]:
        passage[a:b] = True
    assert 0 < passage.sum() < n / 2
    for seg in models.segments:
        Zs = z["Z"][seg.start:seg.end][~passage[seg.start:seg.end]]
        err = np.sqrt(np.mean((models.actions[seg.action].reconstruct(Zs) - Zs) ** 2))
        assert err < 0.5 * Zs.std(), (seg, err, Zs.std())


def test_segment_file_preset_on_cmu(tmp_path, shared_dir):
    cmu = shared_dir / "data" / "cmu"
    cfg = compose(["+experiment=segment_file", f"data.path={cmu / '86_01.amc'}", "data.rate_hz=120",
                   f"data.labels={cmu / '86_01.labels.csv'}", "progress=false", "reducer.max_iter=100",
                   "baselines=[barbic_pca]", "figures=false"])
    metrics = run(cfg, tmp_path)
    assert metrics["recording"]["samples"] == 4579
    assert "barbic_pca" in metrics["baselines"]
    assert (tmp_path / "segments.csv").exists()


def test_segment_mocap_preset_on_a_cmu_trial(tmp_path, shared_dir):
    """The human-motion default on a four-channel CMU trial with its annotated transition windows."""
    cmu = shared_dir / "data" / "cmu"
    trial = cmu / "4ch" / "86_02"
    cfg = compose(["+experiment=segment_mocap", f"data.path={trial}.csv", "data.rate_hz=120",
                   f"data.labels={trial}.labels.csv", f"data.windows={cmu / 'aca_windows.csv'}",
                   "progress=false", "baselines=[]"])
    metrics = run(cfg, tmp_path)
    rows = _rows(tmp_path / "segments.csv")
    assert list(rows[0]) == ["start", "end", "action", "kind", "behaviour"]
    assert {r["kind"] for r in rows} <= {"cycle", "stroke", "still"}
    assert {r["behaviour"] for r in rows} <= {"", *metrics["after_merge"]["label_names"]}
    on_disk = json.loads((tmp_path / "metrics.json").read_text())
    est = on_disk["segmenter"]["estimates"]
    assert 0.2 <= est["period_s"] <= 4.0 and est["noise_std"] > 0
    assert 3 <= on_disk["reducer"]["dims"] <= 4  # the Kaiser selection on four channels, at least 3
    after = on_disk["after_merge"]
    assert after["f1_window"] >= after["f1"]  # a cut inside an annotated window counts as well
    assert 0 <= after["ari"] <= 1 and after["frame_accuracy"] > 0.5
    assert (tmp_path / "timeline.png").exists()


def test_segmentation_sweep_study(tmp_path):
    """Two finished 'jobs' of a sweep folder -> one table and one figure."""
    for i, alpha in enumerate((0.05, 0.1)):
        job = tmp_path / f"{i}_segmenter.alpha={alpha}"
        (job / ".hydra").mkdir(parents=True)
        cfg = compose(["+experiment=soccer_seg", "segmenter=cnlpca", f"segmenter.alpha={alpha}"])
        (job / ".hydra" / "config.yaml").write_text(OmegaConf.to_yaml(cfg))
        (job / "metrics.json").write_text(json.dumps({
            "segmenter": {"n_before_merge": 10 - i, "n_after_merge": 7, "n_actions": 6, "seconds": 9.0},
            "before_merge": {"precision": 0.6 + i / 10, "recall": 1.0},
            "after_merge": {"precision": 1.0, "recall": 1.0, "types_captured": 6}}))
    r = subprocess.run([sys.executable, "experiments/seg_sweep.py", str(tmp_path)], capture_output=True,
                       text=True, cwd=str(pytest.importorskip("hoapexp.paths").PROJECT_ROOT), timeout=120)
    assert r.returncode == 0, r.stderr
    rows = _rows(tmp_path / "seg_sweep.csv")
    assert [float(r["alpha"]) for r in rows] == [0.05, 0.1]
    assert [int(r["segments_before"]) for r in rows] == [10, 9]
    assert (tmp_path / "seg_sweep.png").stat().st_size > 10_000


def test_sweep_study_of_an_empty_folder_is_one_clear_line(tmp_path):
    r = subprocess.run([sys.executable, "experiments/seg_sweep.py", str(tmp_path)], capture_output=True,
                       text=True, cwd=str(pytest.importorskip("hoapexp.paths").PROJECT_ROOT), timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "no finished runs" in r.stderr


def test_bad_file_is_one_line_and_leaves_no_outputs(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("a,b\n1,2\ninf,3\n4,5\n")
    run_dir = tmp_path / "run"
    r = subprocess.run([sys.executable, "-m", "hoapexp", "+experiment=segment_file", f"data.path={bad}",
                        "data.rate_hz=100", f"hydra.run.dir={run_dir}"], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0, r.stderr
    assert "bad.csv" in r.stderr and "infinite" in r.stderr and "'a'" in r.stderr
    assert sorted(p.name for p in run_dir.iterdir()) == [".hydra", "segment_file.log"]


def _raise_config_error(_):
    from hoapexp.errors import require

    require(False, "segmenter.merge_ratio", -1, "a number > 1")


def test_user_errors_cross_process_boundaries_whole():
    """A ConfigError or DataError raised in a worker process (a sweep job, a benchmark's pool) reaches the
    parent as the same error with the same one-line message, not as a broken pool."""
    import pickle
    from concurrent.futures import ProcessPoolExecutor

    import pytest

    from hoapexp.errors import ConfigError, DataError, ExtraError

    for e in (ConfigError("a.b", 3, "1 or 2"), DataError("file.csv", "no rows", "give a file with rows"),
              DataError("file.csv", "no rows"), ExtraError("ClaSP", "claspy", "peers")):
        back = pickle.loads(pickle.dumps(e))
        assert type(back) is type(e) and str(back) == str(e) and back.__dict__ == e.__dict__
    with ProcessPoolExecutor(1) as pool, pytest.raises(ConfigError, match="segmenter.merge_ratio"):
        pool.submit(_raise_config_error, None).result()

"""experiments/report.py: the reproduction report from finished run folders, the papers' values by ours."""

from __future__ import annotations

import json


def _walk(m: dict) -> dict:
    return {"gyro_rms": m["g"], "distance_m": m["d"], "speed_m_s": m["d"] / 20, "fell": m.get("fell", False),
            "solve_ms_median": 0.8}


def _seg(p_before: float) -> dict:
    ev = {"precision": 1.0, "recall": 1.0, "types_captured": 6, "n_types": 6, "frame_accuracy": 0.98}
    return {"before_merge": {**ev, "precision": p_before}, "after_merge": ev,
            "versions": {"hoapexp": "0.1.0"}}


def test_the_report_sets_every_paper_number_beside_ours(tmp_path, capsys, script):
    rep = script("experiments/report.py")
    walk, seg, recog = tmp_path / "walk_opt", tmp_path / "soccer_seg", tmp_path / "recognition"
    (walk / "segmentation").mkdir(parents=True)
    seg.mkdir()
    recog.mkdir()
    base = _walk({"g": [0.2, 0.3, 0.45], "d": 1.0})
    metrics = {"baseline": base, "versions": {"mujoco": "4.0.1"},
               "optimisers": {"phase": {"final": _walk({"g": [0.16, 0.29, 0.31], "d": 1.0})},
                              "latent3d": {"final": _walk({"g": [0.18, 0.3, 0.3], "d": 1.01})}},
               "speedups": {"x3": {"baseline": _walk({"g": [1, 1, 1], "d": 0.2, "fell": True}),
                                   "phase": _walk({"g": [0.3, 0.3, 0.3], "d": 1.1})}}}
    (walk / "metrics.json").write_text(json.dumps(metrics))
    (walk / "segmentation" / "metrics.json").write_text(json.dumps(_seg(0.75)))
    (seg / "metrics.json").write_text(json.dumps(_seg(0.0)))
    for f in ("latent_actions.png", "distance.png", "allocation.png"):
        (walk / "segmentation" / f).write_bytes(b"png")
    (walk / "frames.png").write_bytes(b"png")
    row = {"P": 0.8, "R": 0.6, "F1": 0.69, "frame_accuracy": 0.78}
    (recog / "recognition.json").write_text(json.dumps({"results": [
        {"kind": "mocap", "methods": {"default": row, "kernel_cpd": {**row, "F1": 0.4}}}]}))
    assert rep.main(["--out", str(tmp_path), "--no-run"]) == 0
    text = (tmp_path / "report.md").read_text()
    # paper 1: 0.88 / 1.00, 5 of 6; here 0.75 / 1.00, 6 of 6
    assert "| paper 1 | 0.880 | 1.000 | - | 5 of 6 | - |" in text
    assert "| 0.750 | 1.000 | 1.000 | 6 of 6 | 0.980 |" in text
    # paper 2: 0.3221 / 0.4509 = 0.714 on the vertical axis; ours 0.31 / 0.45
    assert "0.3221 against 0.4509" in text and "| paper 2 | - | - | 0.714 |" in text
    assert "| phase | 0.800 | 0.967 | 0.689 |" in text
    # the faster gait is judged by its speed: 1.1 m in 20 s against the 1x replay's 1.0 m
    assert "| x3 | phase | 0.055 | 1.100 | no |" in text and "phase at x3: 1.10x" in text
    assert "![Fig 11 (paper 1): frames of the original and the optimised walks](walk_opt/frames.png)" in text
    assert "distance.png" in text
    assert "*(Fig 6: distances before merging: before_merge_distance.png not" in text
    assert "| kernel_cpd | 0.800 | 0.600 | 0.400 | 0.780 |" in text
    assert "| latent3d | 0.900 | 1.000 | 0.667 | 1.010 | 0.800 |" in text
    assert "written:" in capsys.readouterr().out


def test_nothing_to_report_is_one_line(tmp_path, capsys, script):
    assert script("experiments/report.py").main(["--out", str(tmp_path), "--no-run"]) == 2
    assert "no walk_opt or soccer_seg run" in capsys.readouterr().err
    assert not (tmp_path / "report.md").exists()

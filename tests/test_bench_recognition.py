"""benchmarks/bench_recognition.py on one labelled recording: every method scored, the report written."""

from __future__ import annotations

import json


def test_one_cmu_trial_through_every_method(shared_dir, tmp_path, capsys, script):
    bench = script("benchmarks/bench_recognition.py")
    cases = [c for c in bench.real_cases(shared_dir) if c["name"] == "cmu4 86_07"]
    assert len(cases) == 1 and len(bench.sim_cases("full")) == 27 and len(bench.sim_cases("small")) == 9
    res = bench.run_case(cases[0], None)
    for m in ("default", "default_before", "cnlpca", "cnlpca_before", *bench.PEERS):
        scores = res["methods"][m]
        assert "error" in scores or 0 <= scores["F1"] <= 1, m
    d = res["methods"]["default"]
    assert d["n_true_cuts"] == 9 and len(d["kinds"]) == len(d["cuts"]) + 1
    assert res["estimates"]["period_s"] > 0 and "max_same" in res["margins"]
    checks = bench.report([res], None, tmp_path)
    text = capsys.readouterr().out
    assert "real motion capture (segment_mocap)" in text and "cmu4 86_07" in text
    assert any("mean F1" in t for t, _ in checks)
    saved = json.loads((tmp_path / "recognition.json").read_text())
    assert saved["results"][0]["name"] == "cmu4 86_07"
    lines = (tmp_path / "recognition.csv").read_text().splitlines()
    assert lines[0].startswith("recording,method,P,R,F1") and len(lines) >= 1 + 6
    assert (tmp_path / "recognition.png").stat().st_size > 0


def test_no_data_is_one_line(tmp_path, capsys, script):
    bench = script("benchmarks/bench_recognition.py")
    assert bench.main(["--shared", str(tmp_path), "--sim", "none", "--out", str(tmp_path / "o")]) == 2
    assert "no labelled recordings" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()

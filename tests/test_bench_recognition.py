"""benchmarks/bench_recognition.py on one labelled recording: every method scored, the report written; the
peers on the channels (benchmarks/channel_peers.py) on signals whose change is known."""

from __future__ import annotations

import json

import numpy as np


def test_one_cmu_trial_through_every_method(shared_dir, tmp_path, capsys, script):
    bench = script("benchmarks/bench_recognition.py")
    cases = [c for c in bench.real_cases(shared_dir) if c["name"] == "cmu4 86_07"]
    assert len(cases) == 1 and len(bench.sim_cases("full")) == 27 and len(bench.sim_cases("small")) == 9
    assert {c["group"] for c in bench.real_cases(shared_dir)} == {bench.G4, bench.GAMC, bench.GM6}
    res = bench.run_case(cases[0], None)
    assert res["group"] == bench.G4 and res["channels"] == 4
    for m in ("default", "default_before", "cnlpca", "cnlpca_before", *bench.PEERS, *bench.CHANNEL_PEERS):
        scores = res["methods"][m]
        assert "error" in scores or 0 <= scores["F1"] <= 1, m
    assert "claspy" not in res["methods"] and "claspy_channels" not in res["methods"]
    d = res["methods"]["default"]
    assert d["n_true_cuts"] == 9 and len(d["kinds"]) == len(d["cuts"]) + 1
    assert res["estimates"]["period_s"] > 0 and "max_same" in res["margins"]
    h = res["methods"]["hmm_channels"]
    assert 2 <= h["n_states"] <= 12 and h["n_states"] == min(h["bic"], key=lambda k: h["bic"][k])
    assert all(0 < c < res["frames"] for c in res["methods"]["kernel_cpd_channels"]["cuts"])
    checks = bench.report([res], None, tmp_path)
    text = capsys.readouterr().out
    assert f"{bench.G4}: the default config on each recording" in text and "cmu4 86_07" in text
    assert f"{bench.G4}: mean over the group" in text and "hmm_channels" in text
    assert any(t.startswith(f"{bench.G4}: mean F1") for t, _ in checks)
    assert any(t.startswith(f"{bench.G4}: mean ARI") for t, _ in checks)
    saved = json.loads((tmp_path / "recognition.json").read_text())
    assert saved["results"][0]["name"] == "cmu4 86_07"
    lines = (tmp_path / "recognition.csv").read_text().splitlines()
    assert lines[0].startswith("recording,method,P,R,F1") and len(lines) >= 1 + 8
    assert any(",hmm_channels," in x and x.endswith(f",{bench.G4},channels") for x in lines)
    assert (tmp_path / "recognition.png").stat().st_size > 0


def _two_regimes(rate_hz: float, n: int, change: int) -> np.ndarray:
    rng = np.random.default_rng(3)
    X = rng.normal(size=(n, 3))
    X[change:] = X[change:] * [2.0, 1.0, 0.5] + [4.0, -3.0, 2.0]
    return X * [1.0, 20.0, 0.01]  # channels of unlike scales: the peers z-score them


def test_channel_kernel_cpd_cuts_in_frames_of_the_recording(script):
    cp = script("benchmarks/channel_peers.py")
    for rate, change in ((120.0, 1203), (100.0, 1501)):
        cuts = cp.kernel_cpd(_two_regimes(rate, 3000, change), rate)
        assert len(cuts) == 1 and abs(cuts[0] - change) <= rate / cp.GRID_HZ, (rate, cuts)


def test_hmm_finds_the_change_and_the_two_states(script):
    cp = script("benchmarks/channel_peers.py")
    h = cp.hmm(_two_regimes(120.0, 2400, 1203), 120.0)
    assert h["n_states"] == 2
    (a0, b0, s0), (a1, b1, s1) = h["segments"]
    assert a0 == 0 and b0 == a1 and b1 == 2400 and s0 != s1 and abs(b0 - 1203) <= 4


def test_min_duration_gives_short_runs_to_the_longer_neighbour(script):
    cp = script("benchmarks/channel_peers.py")
    s = np.array([0] * 10 + [1] * 2 + [0] * 5 + [2] * 3 + [1] * 12)
    assert cp.min_duration(s, 4) == [(0, 20, 0), (20, 32, 1)]
    assert cp.min_duration(np.array([0, 1, 0, 1]), 5) == [(0, 4, 1)]  # ties: the left neighbour
    assert cp.min_duration(np.array([3, 3, 3]), 5) == [(0, 3, 3)]


def test_no_data_is_one_line(tmp_path, capsys, script):
    bench = script("benchmarks/bench_recognition.py")
    assert bench.main(["--shared", str(tmp_path), "--sim", "none", "--out", str(tmp_path / "o")]) == 2
    assert "no labelled recordings" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()

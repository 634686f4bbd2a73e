"""experiments/report.py: the reproduction report from finished run folders, the papers' values by ours, each
result credited to what produced it; a key a run lacks reads "not in this run"."""

from __future__ import annotations

import json


def _walk(g, d, fell=False, **more) -> dict:
    return {"gyro_rms": g, "distance_m": d, "speed_m_s": d / 20, "fell": fell, "solve_ms_median": 0.8, **more}


def _seg(p_before: float, captured: list[str]) -> dict:
    names = ["walk", "turn_right", "turn_left", "side_step_right", "side_step_left", "kick"]
    ev = {"precision": 1.0, "recall": 1.0, "types_captured": len(captured), "n_types": 6,
          "frame_accuracy": 0.98, "label_names": names, "captured": captured}
    return {"before_merge": {**ev, "precision": p_before, "recall": 0.0, "cut_offset_s": 0.81,
                             "tolerance_s": 0.5}, "after_merge": ev, "versions": {"hoapexp": "0.1.0"}}


BASE = _walk([0.2, 0.3, 0.5], 1.0)


def _study(optimisers: dict, stabilised: dict | None = None, speedups: dict | None = None) -> dict:
    m = {"baseline": BASE, "versions": {"mujoco": "4.0.1"},
         "optimisers": {k: {"final": v} for k, v in optimisers.items()}}
    if stabilised is not None:
        m["stabilised"] = stabilised
    if speedups is not None:
        m["speedups"] = speedups
    return m


def _write(folder, metrics):
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "metrics.json").write_text(json.dumps(metrics))


def test_the_report_credits_each_result_to_what_produced_it(tmp_path, capsys, script):
    rep = script("experiments/report.py")
    names = ["walk", "turn_right", "turn_left", "side_step_right", "side_step_left", "kick"]
    # walk_opt: the optimisers on the stabiliser; the stabilised replay the fastest walk at 2x
    stab = _walk([0.12, 0.15, 0.30], 1.0, distance_ratio=1.0, under_optimisers=True)
    walk = _study({"phase": _walk([0.09, 0.14, 0.25], 1.0, distance_ratio=1.0),
                   "latent3d": _walk([0.08, 0.13, 0.20], 1.01, distance_ratio=1.01, solve_ms_median=3.0)},
                  stab, {"x2": {"baseline": _walk([1, 1, 1], 1.2, speed_ratio=1.18),
                                "stabilised": _walk([1, 1, 1], 1.4, speed_ratio=1.40),
                                "phase": _walk([1, 1, 1], 1.1, speed_ratio=1.12),
                                # speed along its own heading 1.3 / 20 s: its speed_ratio is what counts
                                "latent3d": _walk([1, 1, 1], 1.3, speed_ratio=1.17)}})
    paper = _study({"phase": _walk([0.22, 0.31, 0.52], 1.0, distance_ratio=0.99),
                    "latent3d": _walk([0.21, 0.30, 0.55], 1.0, distance_ratio=1.0)},
                   speedups={"x3": {"baseline": _walk([1, 1, 1], 0.2, True, speed_ratio=0.2)}})
    plain = _study({"phase": _walk([0.18, 0.28, 0.45], 1.0, distance_ratio=1.0),
                    "latent3d": _walk([0.19, 0.27, 0.40], 1.0, distance_ratio=1.0)})
    _write(tmp_path / "walk_opt", walk)
    _write(tmp_path / "walk_opt" / "segmentation", _seg(0.75, names[:5]))
    _write(tmp_path / "walk_opt_paper", paper)
    _write(tmp_path / "walk_opt_plain", plain)
    _write(tmp_path / "soccer_seg", _seg(0.0, names))
    for f in ("latent_actions.png", "distance.png", "allocation.png"):
        (tmp_path / "walk_opt" / "segmentation" / f).write_bytes(b"png")
    (tmp_path / "walk_opt" / "frames.png").write_bytes(b"png")
    (tmp_path / "recognition").mkdir()
    row = {"P": 0.845, "R": 0.639, "F1": 0.699, "frame_accuracy": 0.781}
    (tmp_path / "recognition" / "recognition.json").write_text(json.dumps({
        "results": [{"kind": "mocap", "methods": {"default": row, "kernel_cpd": {**row, "F1": 0.4}}}],
        "targets": [["real: mean P 0.845 >= 0.90", False], ["real: mean F1 0.699 ahead of every peer", True],
                    ["sim, noise 0: every session P and R >= 0.95", True]]}))
    (tmp_path / "run_times.json").write_text(json.dumps({"walk": 540.0, "seg": 30.0}))
    assert rep.main(["--out", str(tmp_path), "--no-run"]) == 0
    text = (tmp_path / "report.md").read_text()
    # paper 1: 0.88 / 1.00, 5 of 6, the kick missed; its method here misses the kick too, the default none
    assert "| paper 1 | 0.880 | 1.000 | - | 5 of 6 | kick | - |" in text
    assert "| 0.750 | 1.000 | 1.000 | 5 of 6 | kick | 0.980 |" in text
    assert "| 0.000 | 1.000 | 1.000 | 6 of 6 | none | 0.980 |" in text
    assert "Its method here finds 5 of 6 (missing: kick)." in text
    assert "The default here finds 6 of 6, the kick among them." in text
    assert "0.81 s from it on average (tolerance 0.50 s)" in text
    # the 1x ledger: each walk named for what produced it, paper 2 beside
    P = rep.PRODUCERS
    papers, ours = "the papers' setup: gyro-only F, one-step objective", "the project's objective"
    assert f"| plain replay | {P['baseline']} | 0.200 | 0.300 | 0.500 | 1.000 |" in text
    assert f"| stabilised replay | {P['stabilised']} | 0.120 | 0.150 | 0.300 | 0.600 | 0.500 | 0.600 |" \
        in text
    assert f"| phase, on the plain loop | {P['phase']}, {papers} | 0.220 |" in text
    assert f"| latent3d, on the plain loop | {P['latent3d']}, {ours} | 0.190 |" in text
    assert f"| phase, on the stabiliser | {P['phase']}, {ours} | 0.090 |" in text
    assert "| paper 2, optimised | its phase optimiser on the plain loop | - | - | 0.322 | - | - | 0.714 |" \
        in text
    # the credit: most of the yaw reduction is the stabiliser's
    assert "The gyro-feedback stabiliser alone, with no learning, brings the vertical gyro to 0.600" in text
    assert ("The latent3d optimiser learning on top of the stabiliser reaches 0.400: of its 0.600 below the "
            "plain replay, 0.400 is the stabiliser's and 0.200 the optimiser's.") in text
    assert ("On the plain loop in the papers' setup the phase optimiser reaches 1.040: not steadier than the "
            "plain replay") in text
    assert "with the project's objective the latent3d optimiser reaches 0.800: steadier than" in text
    # faster gaits by speed_ratio, the stabiliser's walk never called an optimiser's
    assert f"| x2 | walk_opt | latent3d | {P['latent3d']}, on the stabiliser, {ours} | 0.065 | 1.170 | no |" \
        in text
    assert f"| x3 | walk_opt_paper | baseline | {P['baseline']} | 0.010 | 0.200 | yes |" in text
    fastest = next(ln for ln in text.splitlines() if "fastest optimised walk" in ln)
    assert f"is {P['latent3d']}, on the stabiliser, {ours} at x2: 1.17x" in fastest
    assert f"The fastest walk of all is {P['stabilised']} at x2: 1.40x; it is not an optimiser's." in text
    # the real recordings' targets, and the run time as measured
    assert "| real: mean P 0.845 >= 0.90 | MISS |" in text
    assert "| real: mean F1 0.699 ahead of every peer | PASS |" in text
    assert "sim, noise 0" not in text
    assert "| kernel_cpd | 0.845 | 0.639 | 0.400 | 0.781 |" in text
    assert "(wall clock): walk_opt 9.0 min, soccer_seg 0.5 min; 9.5 min in all." in text
    assert "![Fig 11 (paper 1): frames of the plain replay and the optimised walks](walk_opt/frames.png)" \
        in text
    assert "*(Fig 6: distances before merging: before_merge_distance.png not in this run)*" in text
    assert "written:" in capsys.readouterr().out


def test_a_run_without_the_newer_keys_reads_not_in_this_run(tmp_path, script):
    """A walk run without a stabiliser, without speed_ratio and without faster gaits of the optimisers, and a
    recognition run without targets: the report is written, each missing figure named."""
    rep = script("experiments/report.py")
    _write(tmp_path / "walk_opt", _study({"phase": _walk([0.16, 0.29, 0.31], 1.0)},
                                         speedups={"x3": {"baseline": _walk([1, 1, 1], 0.2, True)}}))
    (tmp_path / "recognition").mkdir()
    (tmp_path / "recognition" / "recognition.json").write_text(json.dumps({"results": []}))
    assert rep.main(["--out", str(tmp_path), "--no-run"]) == 0
    text = (tmp_path / "report.md").read_text()
    P = rep.PRODUCERS
    assert f"| stabilised replay | {P['stabilised']} | not in this run |" in text
    assert "The stabilised replay is not in this run" in text
    assert f"| x3 | walk_opt | baseline | {P['baseline']} | 0.010 | not in this run | yes |" in text
    assert "an optimised walk that stays up at a faster gait is not in this run" in text
    assert "Its targets: not in this run." in text
    assert "Run time: every run was reused" in text


def test_nothing_to_report_is_one_line(tmp_path, capsys, script):
    assert script("experiments/report.py").main(["--out", str(tmp_path), "--no-run"]) == 2
    assert "no walk_opt, walk_opt_paper or soccer_seg run" in capsys.readouterr().err
    assert not (tmp_path / "report.md").exists()


def test_the_runs_it_makes_are_commands_that_compose(tmp_path, monkeypatch, script):
    """What a cold report runs: walk_opt, then walk_opt_paper and walk_opt without the stabiliser on its
    segmentation, and the main job; each command line passes the app's own check; each wall time is kept."""
    from hoapexp.config_check import precheck_command_line

    rep = script("experiments/report.py")
    made = []

    def run(cmd, log, ok=(0,)):
        args = cmd[3:]
        precheck_command_line(args)
        out = next(a.split("=", 1)[1] for a in args if a.startswith("hydra.run.dir="))
        _write(tmp_path / out, _study({}))
        if "+experiment=walk_opt" in args:
            _write(tmp_path / out / "segmentation", _seg(0.75, []))
        made.append(args)
        return 60.0

    monkeypatch.setattr(rep, "_run", run)
    used = rep.ensure_runs(tmp_path, {}, True, tmp_path / "no_shared")
    assert [a[1] for a in made] == ["+experiment=walk_opt", "+experiment=walk_opt_paper",
                                    "+experiment=walk_opt", "+experiment=soccer_seg"]
    assert {a[0] for a in made} == {"robot=hoap2"}
    seg = f"regen.segmentation_run={tmp_path / 'walk_opt' / 'segmentation'}"
    assert seg in made[1] and seg in made[2]
    assert {"stabiliser=none", "regen.stabilise_optimisers=false"} <= set(made[2])
    assert used["walk_plain"] == tmp_path / "walk_opt_plain" and used["recog"] is None
    times = json.loads((tmp_path / "run_times.json").read_text())
    assert times == {"walk": 60.0, "walk_paper": 60.0, "walk_plain": 60.0, "seg": 60.0}
    # another robot's report: every run it makes is given that robot
    made.clear()
    rep.ensure_runs(tmp_path / "g1", {}, True, tmp_path / "no_shared", robot="g1")
    assert len(made) == 4 and {a[0] for a in made} == {"robot=g1"}


def test_the_latent_optimisers_own_walks_are_not_its_peers(script):
    """At a faster gait with a new cycle, the cycle's walk and the step-by-step one are the latent optimiser's
    own: when the cycle's is the fastest walk that stays up, the report credits the latent optimiser and does
    not call the cycle's walk "not an optimiser's"; a faster peer that stays up is still named as one."""
    rep = script("experiments/report.py")
    stab = _walk([0.12, 0.15, 0.30], 1.0, under_optimisers=True)
    fast = {"baseline": _walk([1, 1, 1], 0.3, True, speed_ratio=1.38),
            "stabilised": _walk([1, 1, 1], 0.9, True, speed_ratio=2.86),
            "phase": _walk([1, 1, 1], 1.0, speed_ratio=0.99),
            "cycle": _walk([1, 1, 1], 2.8, speed_ratio=2.65),
            "latent3d_steps": _walk([1, 1, 1], 2.5, speed_ratio=2.35),
            "latent3d": _walk([1, 1, 1], 2.8, speed_ratio=2.65, **{"from": "the new cycle"})}
    walk = _study({"phase": _walk([0.09, 0.14, 0.25], 1.0)}, stab, {"x3": fast})
    text = "\n".join(rep._speed_section({"walk": walk}))
    P = rep.PRODUCERS
    assert f"fastest optimised walk that stays up is {P['latent3d']}, on the stabiliser" in text
    assert "not an optimiser's" not in text
    fast["stabilised"] = _walk([1, 1, 1], 3.0, speed_ratio=3.0)
    text = "\n".join(rep._speed_section({"walk": walk}))
    assert f"The fastest walk of all is {P['stabilised']} at x3: 3.00x; it is not an optimiser's." in text

"""benchmarks/bench_robustness.py: its perturbed simulators change the model and push the torso, a session
runs on them, and the targets read the cases."""

from __future__ import annotations

import numpy as np


def test_perturbed_models_and_a_push_on_a_short_session(script):
    bench = script("benchmarks/bench_robustness.py")
    from hoapexp.data.soccer import SoccerSession
    from hoapexp.sim.simulator import Simulator

    nominal = Simulator("hoap2")
    heavy = bench.perturbed(("mass", 1.1), None)("hoap2")
    assert abs(heavy.model.body_mass.sum() / nominal.model.body_mass.sum() - 1.1) < 1e-12
    soft = bench.perturbed(("gains", 0.7), None)("hoap2")
    assert np.allclose(soft.model.actuator_gainprm[:, 0], 0.7 * nominal.model.actuator_gainprm[:, 0])

    ss = SoccerSession(behaviours=["walk"], steps_per_behaviour=2, progress=False, cache_dir="",
                       allow_fall=True)
    base = ss.generate()
    pushed = ss.generate(simulator=bench.perturbed(("push", "left", 6), 1.0))
    # the push moves the base to the left of where the nominal walk puts it, from the push on
    k = int(round(1.3 / base.dt))
    before = int(round(0.99 / base.dt))
    assert np.allclose(pushed.base_pos[:before], base.base_pos[:before])
    assert pushed.base_pos[k, 1] - base.base_pos[k, 1] > 0.005
    beh = bench.behaviours(base)
    assert [b["name"] for b in beh] == ["walk"] and beh[0]["fwd"] > 0


def test_targets_name_the_cases_that_fall(script):
    bench = script("benchmarks/bench_robustness.py")
    rows = [{"run": "session", "mujoco": "4.0.1", "case": c, "fell": f, "behaviours_ok": 7 - 6 * f,
             "behaviours": 7, "walk_fwd_m": 1.0, "heading_deg": 0.0, "real_time_x": 12.0}
            for c, f in (("nominal", False), ("push left 6%", True), ("push forward 6%", False),
                         ("mass x1.1", False), ("gains x0.7", True))]
    checks = dict(bench.targets(rows))
    falls = [t for t in checks if t.startswith("session: every case")][0]
    assert not checks[falls] and "gains x0.7 (4.0.1)" in falls
    assert checks[[t for t in checks if t.startswith("MuJoCo 4.0.1: the 6 %")][0]]  # one of two: allowed
    assert checks[[t for t in checks if "mass x1.1" in t][0]]


def test_the_standing_reference_survives_a_small_push_and_not_a_large_one(script):
    bench = script("benchmarks/bench_robustness.py")
    small = bench.stand_case(("push", "left", 2), bench.STAND_PUSH_AT)
    large = bench.stand_case(("push", "forward", 6), bench.STAND_PUSH_AT)
    assert not small["fell"] and small["max_tilt_deg"] < 10
    assert large["fell"] and large["fall_time"] > bench.STAND_PUSH_AT
    rows = [{"run": "stand", "mujoco": "4.0.1", "case": "push left 2%", **small}]
    assert "push left 2%" in bench.stand_table(rows)

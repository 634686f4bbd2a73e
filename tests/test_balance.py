"""Balance feedback (hoapexp.gait.balance): a forward push the open-loop walk falls under is survived,
the undisturbed walk is kept, the gains come from the model, and the option is checked."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hoapexp.data.soccer import SoccerSession
from hoapexp.errors import ConfigError, DataError
from hoapexp.gait.balance import BalanceFeedback, BalanceGains
from hoapexp.gait.body import Body
from hoapexp.gait.preview import GRAVITY
from hoapexp.robot.loader import load_robot
from hoapexp.sim.simulator import Simulator

WALK = dict(behaviours=["walk"], steps_per_behaviour=10, progress=False, cache_dir="", allow_fall=True)


@pytest.fixture(scope="module")
def open_walk():
    ss = SoccerSession(**WALK)
    return ss.generate()


def test_a_forward_push_that_fells_the_open_loop_walk_is_survived_closed_loop(open_walk, script):
    bench = script("benchmarks/bench_robustness.py")  # its pushed simulator and mid-stance times
    at = bench._mid_stance(open_walk.foot_force, open_walk.t, 0.5 * open_walk.t[-1])
    falls = {}
    for balance in (False, True):
        ss = SoccerSession(**WALK, balance=balance)
        ss.generate(simulator=bench.perturbed(("push", "forward", 4), at))
        falls[balance] = ss.fell_
    assert falls == {False: True, True: False}


def test_the_undisturbed_walk_is_kept(open_walk):
    ss = SoccerSession(**WALK, balance=True)
    rec = ss.generate()
    assert not ss.fell_
    travel = [np.linalg.norm(r.base_pos[-1, :2] - r.base_pos[0, :2]) for r in (open_walk, rec)]
    assert travel[1] == pytest.approx(travel[0], rel=0.05)
    # the targets sent differ from the plan's (the feedback acts), within the actuators' ranges
    assert not np.array_equal(rec.q_cmd, open_walk.q_cmd)
    sim = Simulator("hoap2")
    assert np.all(rec.q_cmd >= sim._ctrl_lo - 1e-12) and np.all(rec.q_cmd <= sim._ctrl_hi + 1e-12)


def test_gains_come_from_the_model():
    robot = load_robot("hoap2")
    g = BalanceGains.from_model(robot, zc=0.2, dt=0.005)
    assert g.omega == pytest.approx(math.sqrt(GRAVITY / 0.2))
    kp = robot.mj_model.actuator_gainprm[robot.mj_actuator_id["lleg_joint_5"], 0]
    assert g.damping == pytest.approx(2 * robot.total_mass() * 0.2**2 * g.omega / kp)
    assert g.max_step == pytest.approx(0.5 * Body(robot).geometry.thigh)
    with pytest.raises(ConfigError, match="zc"):
        BalanceGains.from_model(robot, zc=0.0, dt=0.005)


def test_bad_plan_and_option():
    class NoPhases:
        phases: list = []

    with pytest.raises(DataError, match="phases"):
        BalanceFeedback(NoPhases(), 0.2, load_robot("hoap2"))
    with pytest.raises(ConfigError, match="balance"):
        SoccerSession(balance="yes").validate()

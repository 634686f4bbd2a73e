"""The policies without an optimiser: the plain replay (a constant phase rate) and the exploration of the
learning loop's iteration 0 (random phase steps, random offsets from the action's curve, and at a faster
gait the postures the joint speed limit lets the robot reach)."""

from __future__ import annotations

import numpy as np

from hoapexp.errors import ConfigError
from hoapexp.regen.control.execute import Policy


class ConstantRate(Policy):
    """The plain replay: theta advances by ``rate * dt`` every step."""

    def __init__(self, step: float):
        if not step > 0:
            raise ConfigError("regen.speed", step, "a positive phase step")
        self.step = float(step)

    def reset(self, theta0: float) -> None:
        self.theta = float(theta0)

    def command(self, state_hist, k):
        self.theta += self.step
        return self.theta, None, {}


class RandomRate(Policy):
    """Exploration: theta advances by a random step in (low, eps_theta] (uniform, seeded), a new step drawn
    every ``hold`` control steps (1: every step; longer holds let F see what a sustained change of rate
    does, which a receding-horizon objective asks of it)."""

    def __init__(self, eps_theta: float, seed: int, low: float = 0.0, hold: int = 1):
        # hold is checked where it comes from: regen.explore.hold_steps (hoapexp.regen.study.settings)
        self.eps_theta, self.seed, self.low, self.hold = float(eps_theta), int(seed), float(low), hold

    def reset(self, theta0: float) -> None:
        self.theta = float(theta0)
        self.rng = np.random.default_rng(self.seed)

    def command(self, state_hist, k):
        if k % self.hold == 0:
            # uniform on (low, eps]: 1 - U[0, 1) is in (0, 1]
            self.step = self.low + (self.eps_theta - self.low) * (1.0 - self.rng.random())
        self.theta += self.step
        return self.theta, None, {}


class RandomLatent(RandomRate):
    """Exploration for the latent optimiser's F: the phase as :class:`RandomRate`, and the latent point off
    the action's curve, ``z = curve(theta) + radius * e``. A new offset ``e`` is drawn uniformly in the unit
    ball every ``hold`` control steps, and ``e`` moves linearly from the last one to it over those steps, so
    F sees postures inside the optimiser's tube, not only on its curve. ``curve`` maps (N,) phases to (N, 3)
    points; ``feasible(z)`` says whether a point's decoded joints are inside their limits (an offset that
    leaves them is halved until they hold, at most 6 times, else dropped)."""

    def __init__(self, eps_theta: float, seed: int, radius: float, curve, feasible, low: float = 0.0,
                 hold: int = 1):
        super().__init__(eps_theta, seed, low=low, hold=hold)
        self.radius, self.curve, self.feasible = float(radius), curve, feasible

    def reset(self, theta0: float) -> None:
        super().reset(theta0)
        self.e_from = self.e_to = np.zeros(3)

    def _ball(self) -> np.ndarray:
        v = self.rng.normal(size=3)
        return v / max(np.linalg.norm(v), 1e-12) * self.rng.random() ** (1.0 / 3.0)

    def command(self, state_hist, k):
        if k % self.hold == 0:
            self.e_from, self.e_to = self.e_to, self._ball()
        theta, _, info = super().command(state_hist, k)
        w = (k % self.hold + 1) / self.hold
        e = (1.0 - w) * self.e_from + w * self.e_to
        c = self.curve(np.array([theta]))[0]
        for _ in range(6):
            z = c + self.radius * e
            if self.feasible(z):
                return theta, z, info
            e = 0.5 * e
        return theta, c, info


class RandomReach(RandomLatent):
    """Exploration of a faster gait for the latent optimiser's F: the phase and a target offset as
    :class:`RandomLatent`'s (``z* = curve(theta) + radius * e``), and the point sent the one of the segment
    from the last point sent towards z* that a step of the joint speed limit reaches: ``reach(z_prev, z*)``
    -> z (the latent optimiser's feasible set, so that F sees the postures it chooses among, off the curve
    where the gait is too fast for its curve)."""

    def __init__(self, eps_theta: float, seed: int, radius: float, curve, reach, low: float = 0.0,
                 hold: int = 1):
        super().__init__(eps_theta, seed, radius, curve, lambda z: True, low=low, hold=hold)
        self.reach = reach

    def reset(self, theta0: float) -> None:
        super().reset(theta0)
        self.z = self.curve(np.array([theta0]))[0]

    def command(self, state_hist, k):
        theta, target, info = super().command(state_hist, k)
        self.z = self.reach(self.z, target)
        return theta, self.z, info


class CycleRate(Policy):
    """A faster gait's new cycle replayed: theta advances by ``step`` every control step, and the point sent
    is the one towards the (deformed) curve's point ``curve(theta)`` that a step of the joint speed limit
    reaches from the last one, ``reach(z_prev, z*)`` (:func:`hoapexp.regen.replay.limits.reacher`)."""

    def __init__(self, step: float, curve, reach):
        if not step > 0:
            raise ConfigError("regen.speed", step, "a positive phase step")
        self.step, self.curve, self.reach = float(step), curve, reach

    def reset(self, theta0: float) -> None:
        self.theta = float(theta0)
        self.z = self.curve(np.array([theta0]))[0]

    def command(self, state_hist, k):
        self.theta += self.step
        self.z = self.reach(self.z, self.curve(np.array([self.theta]))[0])
        return self.theta, self.z, {}

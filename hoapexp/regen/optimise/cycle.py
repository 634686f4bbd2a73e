"""The faster gaits' cycle search: a new closed curve in the latent space and its pace, found by walking.

A faster setting k asks the robot to go round its cycle k times as fast. The recorded excursions cannot be
followed that fast (the joint speed limit), and a step-by-step optimiser sees only a fraction of a second
ahead (docs/regeneration.md). This search changes the whole cycle at once: the action's curve deformed by a
Fourier series of the phase (:class:`~hoapexp.regen.replay.cycle.CycleOffset`, 3 x B offsets) and the
phase's pace, a fraction ``rho`` of the setting's in [floor, 1], every point sent the one the joint speed
limit lets the robot reach (:class:`~hoapexp.regen.control.explore.CycleRate`). Each candidate is walked
in MuJoCo for the study's whole window from the replay's start (stopped where it falls, or turns three times
the heading limit away, beyond saving); the candidates are ranked by

1. walks that stay up and end the window within the heading limit of their start heading, by their speed
   along the 1x replay's travel;
2. then walks that stay up and turn, by how little (those stopped, after all the others, by how long they
   walked);
3. then falls, by how long they walked,

with no weight between speed, heading and falls to tune. A (mu, lambda) evolution strategy (seeded)
samples ``population`` candidates a generation around the mean of the last generation's three best (the
first generation around the recorded curve at the setting's pace, which is walked too), with one step size
for all (at most the first spread), grown by a quarter after a generation that beat the best walk so far
and shrunk by 15 % after one that did not (a success rule: it neither collapses on the first good walk nor
wanders once it has one). The best walk seen is the new cycle.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from hoapexp.errors import ConfigError
from hoapexp.regen.replay.cycle import CycleOffset, check_harmonics

log = logging.getLogger("hoapexp")
#: the candidates of a generation whose mean the next is drawn around
ELITE = 3


@dataclass(frozen=True)
class Candidate:
    offset: CycleOffset
    pace: float  # the fraction of the setting's phase step

    def describe(self) -> dict:
        return {**self.offset.describe(), "pace": self.pace, "offset_rms": self.offset.size()}


def rank_key(m: dict, max_heading_deg: float, window_s: float) -> tuple[int, float]:
    """The ranking of a walked candidate's metrics ``m`` (``travel_speed``, ``fell``, ``turned``: stopped
    for turning, ``walked_s``, ``heading_drift_deg``): larger is better (see the module docstring)."""
    if m["fell"]:
        return (0, float(m["walked_s"]))
    if m.get("turned"):
        return (1, -3.0 * max_heading_deg - (window_s - float(m["walked_s"])))
    heading = abs(float(m["heading_drift_deg"]))
    if heading > max_heading_deg:
        return (1, -heading)
    return (2, float(m["travel_speed"]))


class CycleSearch:
    """See the module docstring. ``spread``: the first generation's spread of each offset, as a fraction
    of the curve's mean radius; ``max_heading_deg``: the heading change a walk may make over the window (the
    walk callback stops a walk at three times that)."""

    def __init__(self, harmonics=(1, 2), generations: int = 16, population: int = 8, spread: float = 0.15,
                 max_heading_deg: float = 15.0):
        self.harmonics = check_harmonics(harmonics)
        for key, v, low in (("generations", generations, 1), ("population", population, 1)):
            if isinstance(v, bool) or not isinstance(v, int | np.integer) or v < low:
                raise ConfigError(key, v, f"an integer >= {low}")
        for key, v in (("spread", spread), ("max_heading_deg", max_heading_deg)):
            if not (isinstance(v, int | float) and not isinstance(v, bool) and np.isfinite(v) and v > 0):
                raise ConfigError(key, v, "a positive number")
        self.generations, self.population = int(generations), int(population)
        self.spread, self.max_heading_deg = float(spread), float(max_heading_deg)

    def _candidate(self, x: np.ndarray, floor: float) -> Candidate:
        B = 1 + 2 * len(self.harmonics)
        return Candidate(CycleOffset(x[: 3 * B].reshape(3, B), self.harmonics),
                         float(np.clip(x[-1], floor, 1.0)))

    def search(self, walk: Callable[[Candidate], dict], radius: float, floor: float, window_s: float, seed,
               progress: bool = False) -> dict:
        """``walk(candidate)`` -> its metrics over the window of ``window_s`` (see :func:`rank_key`; it
        stops a walk that turns farther than 3 ``max_heading_deg``); ``radius`` the curve's mean radius
        (latent units);
        ``floor`` the smallest pace -> the new cycle (``candidate``), its walk's metrics (``final``), its
        ``rank`` and the search's record (``generations``: per generation its best walk)."""
        from hoapexp.progress import progress_bar

        rng = np.random.default_rng(seed)
        n = 3 * (1 + 2 * len(self.harmonics)) + 1
        mean = np.zeros(n)
        mean[-1] = 1.0
        scale = np.full(n, self.spread * radius)
        scale[-1] = 0.5 * (1.0 - floor)
        step, best, record, t0 = 1.0, None, [], time.perf_counter()
        for g in progress_bar(range(self.generations), desc="cycle search", unit="gen", progress=progress):
            X = mean + step * scale * rng.normal(size=(self.population, n))
            if g == 0:
                X[0] = mean  # the recorded curve at the setting's pace
            walked = []
            for x in X:
                c = self._candidate(x, floor)
                m = walk(c)
                walked.append((rank_key(m, self.max_heading_deg, window_s), c, m, x))
            ranked = sorted(walked, key=lambda w: w[0], reverse=True)
            top = ranked[0]
            improved = best is None or top[0] > best[0]
            if improved:
                best = top
            mean = np.mean([w[3] for w in ranked[:ELITE]], axis=0)
            step = float(np.clip(step * (1.25 if improved else 0.85), 0.05, 1.0))
            record.append({"generation": g, "rank": list(top[0]), **_summary(top[2]), "pace": top[1].pace,
                           "step": step})
        key, cand, m, _ = best
        log.info("cycle search: %d walks in %.0f s; the new cycle (pace %.2f of the setting's, offset RMS "
                 "%.2f) walks %.4f m/s for %.1f s, fell %s, heading %+.1f deg",
                 self.generations * self.population, time.perf_counter() - t0, cand.pace, cand.offset.size(),
                 m["travel_speed"], m["walked_s"], m["fell"], m["heading_drift_deg"])
        return {"candidate": cand, "final": _summary(m), "rank": list(key), "generations": record,
                "n_walks": self.generations * self.population, "seconds": time.perf_counter() - t0}


def _summary(m: dict) -> dict:
    keys = ("travel_speed", "fell", "turned", "walked_s", "heading_drift_deg", "gyro_rms")
    return {k: m[k] for k in keys if k in m}

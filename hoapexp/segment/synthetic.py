"""Synthetic latent sequences with their ground truth, in the style of ruptures' generators.

``closed_curves(order="ABCAD*EF")`` strings together noisy closed 3-D curves (one per letter, the same letter
the same curve), with a non-periodic excursion (``*``: a kick) and short smooth transitions, and returns the
sequence with its labels: ``Z, labels, names = closed_curves(...)``; the true cuts are where labels change.
"""

from __future__ import annotations

import numpy as np

from hoapexp.errors import ConfigError


def _rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _curve_params(k: int, rng: np.random.Generator, spread: float) -> dict:
    """A distinct closed curve: centre, orientation, radii, a second harmonic that bends it."""
    angle = 2 * np.pi * k / 7.0
    centre = spread * np.array([np.cos(angle), np.sin(angle), 0.5 * (-1) ** k])
    return {
        "centre": centre + rng.normal(0, 0.15, 3),
        "rot": _rotation(rng),
        "radii": rng.uniform(0.6, 1.0, 2),
        "h2": rng.uniform(0.1, 0.3),
        "period": rng.uniform(50, 70),
    }


def _curve(p: dict, phase: np.ndarray) -> np.ndarray:
    a, b = p["radii"]
    local = np.stack([a * np.cos(phase), b * np.sin(phase), p["h2"] * np.sin(2 * phase)], 1)
    return local @ p["rot"].T + p["centre"]


def closed_curves(
    order: str = "ABCAD*EF",
    cycles: float | tuple[float, float] = (4.0, 6.0),
    noise: float = 0.02,
    transition: int = 10,
    spread: float = 1.8,
    kick_len: int = 180,
    pause_len: int = 60,
    seed: int = 0,
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """A sequence of behaviours in latent space.

    Args:
        order: one letter per stretch; equal letters are the same closed curve, ``*`` a kick (an open
            excursion out of the previous posture and back, not periodic).
        cycles: cycles per stretch (a number, or a (low, high) range drawn per stretch).
        noise: standard deviation of the white noise added to every coordinate.
        transition: samples over which consecutive stretches are blended (the true cut is at the middle).
        spread: distance of the curves' centres from the origin (radii are 0.6-1.0).
        kick_len: samples of the kick.
        pause_len: samples of a pause (``.``).

    Returns:
        Z (T, 3), labels (T,) int (index into names), names (one per distinct letter, in order of first use;
        the kick is named "kick").
    """
    if not order or any(not (c.isalpha() or c in "*.") for c in order):
        raise ConfigError("order", order, "letters, '*' for a kick and '.' for a pause")
    if noise < 0 or transition < 0:
        raise ConfigError("noise/transition", (noise, transition), "numbers >= 0")
    rng = np.random.default_rng(seed)
    pieces, labels, names = _pieces(order, cycles, spread, kick_len, pause_len, rng)
    Z = np.concatenate(pieces)
    lab = _pause_labels(np.concatenate(labels), pieces, order)
    if transition > 1:
        _blend(Z, pieces, transition)
    Z = Z + rng.normal(0.0, noise, Z.shape)
    return Z, lab.astype(np.int64), names


def _pieces(order: str, cycles, spread: float, kick_len: int, pause_len: int, rng: np.random.Generator
            ) -> tuple[list[np.ndarray], list[np.ndarray], list[str]]:
    """Each stretch of ``order`` (its points and labels, -1 for a pause) and the behaviours' names."""
    names: list[str] = []
    params: dict[str, dict] = {}
    pieces, labels = [], []
    for c in order:
        if c == ".":
            # a pause: the last posture held; its samples go half to each neighbour (a person labelling
            # a session puts the switch inside the pause)
            hold = np.repeat((pieces[-1][-1] if pieces else np.zeros(3))[None], pause_len, 0)
            pieces.append(hold)
            labels.append(np.full(pause_len, -1))
            continue
        name = "kick" if c == "*" else c
        if name not in names:
            names.append(name)
            if name != "kick":
                params[name] = _curve_params(len(params), rng, spread)
        lab = names.index(name)
        if name == "kick":
            seg = _kick(pieces[-1][-1] if pieces else np.zeros(3), kick_len, rng)
        else:
            p = params[name]
            n_cyc = cycles if np.isscalar(cycles) else rng.uniform(*cycles)
            n = int(round(n_cyc * p["period"]))
            phase = rng.uniform(0, 2 * np.pi) + 2 * np.pi * np.arange(n) / p["period"]
            seg = _curve(p, phase)
        pieces.append(seg)
        labels.append(np.full(len(seg), lab))
    return pieces, labels, names


def _kick(start: np.ndarray, kick_len: int, rng: np.random.Generator) -> np.ndarray:
    """Out of the posture ``start`` to a point far from every curve, and back."""
    tip = start + np.array([0.0, 0.0, 2.2]) + rng.normal(0, 0.2, 3)
    s = np.linspace(0.0, 1.0, kick_len)
    bend = np.outer(np.sin(2 * np.pi * s), [0.6, -0.4, 0.0])
    return start + np.outer(np.sin(np.pi * s) ** 2, tip - start) + bend * 0.5


def _pause_labels(lab: np.ndarray, pieces: list[np.ndarray], order: str) -> np.ndarray:
    """The labels with each pause's first half given the behaviour before it, its second half the one
    after it."""
    for k in np.flatnonzero(lab == -1):  # first half of a pause: the behaviour before it
        lab[k] = lab[k - 1] if k > 0 else -1
    for k in np.flatnonzero(lab == -1)[::-1]:
        lab[k] = lab[k + 1]
    if "." in order:  # the second half of each pause: the behaviour after it
        start = 0
        for piece, c in zip(pieces, order, strict=True):
            if c == ".":
                half = len(piece) // 2
                lab[start + half : start + len(piece)] = lab[min(start + len(piece), len(lab) - 1)]
            start += len(piece)
    return lab


def _blend(Z: np.ndarray, pieces: list[np.ndarray], transition: int) -> None:
    """Smooth transitions, in place: the end of each stretch blended into the start of the next over
    ``transition`` samples around the true cut."""
    cut = 0
    for k in range(len(pieces) - 1):
        cut += len(pieces[k])
        h = transition // 2
        a, b = max(cut - h, 0), min(cut + h, len(Z))
        gap = pieces[k + 1][0] - pieces[k][-1]
        # ramp each side half-way towards the other, so the path is continuous across the cut
        Z[a:cut] += 0.5 * gap * (np.arange(a, cut) - a + 1)[:, None] / (cut - a + 1)
        Z[cut:b] -= 0.5 * gap * (b - np.arange(cut, b))[:, None] / (b - cut + 1)

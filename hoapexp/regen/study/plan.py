"""The study's explicit values: each optimiser's settings and terms, each gait's interval.

``optimiser_specs`` builds, before any work, the :class:`~hoapexp.regen.study.loop.OptimiserSpec` of each
optimiser at 1x and its template at the faster gaits, each checked as it will be built (a bad value names
the key the user set: ``optimisers.phase.horizon``, ``optimisers.latent3d.tube_radius``,
``regen.speedup.phase.horizon``, ``regen.cost.phase.lag.weight``). ``gait`` and ``at_speed`` compute the
interval of a speed from the action's phase rate: (theta_{t-1} + floor, theta_{t-1} + floor + eps_theta].
"""

from __future__ import annotations

import dataclasses
import math

from omegaconf import DictConfig, OmegaConf

from hoapexp.components import instantiate_checked
from hoapexp.errors import ConfigError
from hoapexp.regen.objective.terms import Objective, Predicted, Progress
from hoapexp.regen.study.loop import Gait, OptimiserSpec
from hoapexp.regen.study.settings import Regen

TARGETS = {
    "phase": "hoapexp.regen.optimise.phase.PhaseOptimiser",
    "latent3d": "hoapexp.regen.optimise.latent.Latent3DOptimiser",
}


def _with(node, extra: dict | None, key: str, kind: str) -> DictConfig:
    """A copy of an optimiser ``node`` with the keys of ``extra`` set (each a key of the optimiser's config;
    ``key`` names where they were given)."""
    node = OmegaConf.create(OmegaConf.to_container(node, resolve=True))
    for k, v in (extra or {}).items():
        if k not in node or str(k).startswith("_"):
            raise ConfigError(f"{key}.{k}", v, f"keys of conf/optimiser/{kind}.yaml: "
                              + ", ".join(str(x) for x in node if not str(x).startswith("_")))
        node[k] = v
    return node


def _node(cfg: DictConfig, kind: str) -> tuple[DictConfig, str]:
    """The optimiser's settings and their config path: the optimiser option composed at
    ``optimisers.<kind>`` (``conf/config.yaml``'s defaults, ``optimiser@optimisers.<kind>``)."""
    key = f"optimisers.{kind}"
    node = OmegaConf.select(cfg, key)
    if not isinstance(node, DictConfig):
        raise ConfigError("regen.optimisers", kind, f"an optimiser composed at {key}: "
                          f"+optimiser@{key}={kind}, or regen.optimisers without {kind}")
    if str(node.get("_target_")) != TARGETS[kind]:
        raise ConfigError(f"optimiser@{key}", node.get("_target_"), f"the {kind} option ({TARGETS[kind]})")
    return node, key


def merge_terms(base: dict, over: dict | None) -> dict:
    """The terms of ``base`` with ``over``'s merged in: a term set to None is dropped, a mapping updates the
    term's settings (or adds a term, with its ``_target_``)."""
    out = {k: dict(v) for k, v in base.items() if v is not None}
    for name, conf in (over or {}).items():
        if conf is None:
            out.pop(name, None)
        else:
            out[name] = {**out.get(name, {}), **dict(conf)}
    return out


PROGRESS = "hoapexp.regen.objective.Progress"


def with_direction(spec: OptimiserSpec, direction) -> OptimiserSpec:
    """``spec`` with every Progress term that names no direction given ``direction`` (forward, left): the
    way the action's 1x replay travels."""
    d = [float(v) for v in direction]
    terms = {name: ({**conf, "direction": d} if conf is not None and str(conf.get("_target_")) == PROGRESS
                    and conf.get("direction") is None else conf) for name, conf in spec.terms.items()}
    return dataclasses.replace(spec, terms=terms)


def _check(spec: OptimiserSpec, model) -> None:
    """Build the optimiser and its terms and fit each term to F's state (the checks ``setup`` makes; a
    Progress term's direction, set from the 1x replay's travel, checked as forward)."""
    opt = with_direction(spec, (1.0, 0.0)).build()
    sensors = tuple(getattr(model, "sensors", ("gyro",)))
    at = f"{spec.cost_key}.{spec.kind}"
    for name, term in zip([n for n, c in spec.terms.items() if c is not None], opt.terms, strict=True):
        if isinstance(term, Predicted | Progress):
            try:
                term.matrix(opt.horizon, sensors)
            except ConfigError as exc:
                raise ConfigError(f"{at}.{name}.{exc.key}", exc.value, exc.allowed) from None
    try:
        Objective(opt.terms, opt.horizon, sensors)
    except ConfigError as exc:
        raise ConfigError(at, list(spec.terms), exc.allowed) from None


def optimiser_specs(cfg: DictConfig, s: Regen, model) -> dict[str, OptimiserSpec]:
    """By kind, and as ``<kind>@speedup`` the faster gaits' template (its eps_theta the 1x one's until
    :func:`at_speed`); each checked against F ``model``."""
    specs = {}
    for kind in s.optimisers:
        node, key = _node(cfg, kind)
        terms = merge_terms({}, s.cost.of(kind))
        specs[kind] = OptimiserSpec(kind, node, terms, key)
        _check(specs[kind], model)
        if s.speedup.factors:
            over = getattr(s.speedup, kind)
            fast = OptimiserSpec(kind, _with(node, over, f"regen.speedup.{kind}", kind),
                                 merge_terms(terms, s.speedup.cost.of(kind)),
                                 f"regen.speedup.{kind}" if over else key, "regen.speedup.cost")
            _check(fast, model)
            specs[f"{kind}@speedup"] = fast
    return specs


def gait(s: Regen, phase_rate: float, speed: float = 1.0, followable: float = float("inf")) -> Gait:
    """The gait at ``speed`` x the action's phase rate: its nominal step, the interval's floor (at 1x
    regen.phase_floor of the step; faster, regen.speedup.floor of the faster step, or the 1x floor scaled)
    and the schedule a lag term pulls towards: ``speed`` x the 1x step, or where that is beyond the
    ``followable`` factor (:func:`hoapexp.regen.replay.limits.followable_speed`) that factor's step, at least
    the 1x step: a lag term asks for the fastest pace the joints can follow, not for one they cannot."""
    step = phase_rate * s.control_dt
    delta = float(s.phase_floor) * step
    if speed == 1.0:
        return Gait(1.0, step, delta, float(s.duration_s), step)
    sf = s.speedup.floor
    floor = delta * speed if sf is None else float(sf) * step * speed
    schedule = step * max(1.0, min(float(speed), float(followable)))
    return Gait(float(speed), phase_rate * s.control_dt * speed, floor,
                float(s.speedup.duration_s or s.duration_s), schedule)


def around(one: Gait, step: float, duration_s: float) -> Gait:
    """The 1x gait's interval moved to a new nominal ``step`` (a faster gait's new cycle's pace): floor and
    schedule scaled with it, so that the optimiser works around the new cycle as around the recorded one."""
    r = step / one.step
    return Gait(r, step, one.floor * r, float(duration_s), step)


def at_speed(template: OptimiserSpec, eps_1x: float, one: Gait, fast: Gait, s: Regen,
             scaled: bool = False) -> OptimiserSpec:
    """The faster gait's optimiser: the interval (floor_k, floor_k + eps_k] whose upper end is the 1x one's
    scaled by the speed (with regen.speedup.floor; else, or with ``scaled``, eps_theta scaled alike)."""
    k = fast.speed
    width = eps_1x * k if s.speedup.floor is None or scaled else (eps_1x + one.floor) * k - fast.floor
    eps_k = min(width, 2 * math.pi - 1e-6)
    node = OmegaConf.create(OmegaConf.to_container(template.node, resolve=True))
    node.eps_theta = float(eps_k)
    return dataclasses.replace(template, node=node)


def check_specs(cfg: DictConfig, s: Regen) -> dict[str, OptimiserSpec]:
    """Every optimiser of a regen run as it will be built, against F (both inputs built and checked)."""
    for inp in ("theta", "z"):
        model = instantiate_checked("sensorimotor", cfg.sensorimotor, input=inp)
    return optimiser_specs(cfg, s, model)

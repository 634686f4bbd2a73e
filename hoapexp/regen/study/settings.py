"""The walk study's settings (``regen:`` of the config) as one typed schema, registered with Hydra.

Hydra composes the ``regen`` node onto :class:`Regen` (:func:`register`): an unknown key or a value of the
wrong type stops the run when the config is composed, naming the key path (``regen.explore.runs``).
:func:`settings` turns the composed node into the dataclasses and checks each value's range once, raising
ConfigError with the key path. The study reads these objects; nothing is copied key by key.

The objective of each optimiser is a mapping of named cost terms (``regen.cost.<optimiser>.<term>``; the
``cost`` config group, :mod:`hoapexp.regen.objective`); ``regen.speedup.cost`` is merged over it at the
faster gaits (a term set to null is dropped there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any

from omegaconf import DictConfig, OmegaConf

from hoapexp.errors import ConfigError, is_number


@dataclass
class ByOptimiser:
    """The cost terms of each optimiser of the walk study by name, one key per optimiser (``phase``,
    ``latent3d``): ``regen.cost`` and ``regen.speedup.cost``. A key that names no optimiser stops when the
    config is composed."""

    phase: dict[str, Any] = field(default_factory=dict)
    latent3d: dict[str, Any] = field(default_factory=dict)

    def of(self, kind: str) -> dict[str, Any]:
        """The entry of optimiser ``kind`` (empty where none is set)."""
        return dict(getattr(self, kind) or {})


#: the walk study's optimisers (each composed at ``optimisers.<kind>``, conf/optimiser)
OPTIMISERS = tuple(f.name for f in fields(ByOptimiser))
#: how a run sets off (``regen.start``)
STARTS = ("home", "recorded")


def _int(v, low: int = 0) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= low


def _prefixed(prefix: str, exc: ConfigError) -> ConfigError:
    return ConfigError(f"{prefix}.{exc.key}", exc.value, exc.allowed)


@dataclass
class Retime:
    """The action's curve re-timed (phase uniform in time) and refitted on its steady cycles, replayed at
    their phase rate; ``enabled`` false: the CNLPCA curve as segmented, at the mean rate of its segments."""

    enabled: bool = True
    # seconds cut from each end of the action's segments before its steady cycles are found
    margin_s: float = 1.5
    hidden: int = 12
    # a cycle whose period differs from the median by more than this fraction is not steady
    period_tol: float = 0.1
    # L-BFGS iterations refining the command decoder on the re-timed curve (0: its output layer only)
    decoder_iters: int = 300

    def check(self) -> None:
        if not _int(self.hidden, 2):
            raise ConfigError("hidden", self.hidden, "an integer >= 2")
        if not (is_number(self.margin_s) and self.margin_s >= 0):
            raise ConfigError("margin_s", self.margin_s, "a number of seconds >= 0")
        if not 0 < self.period_tol < 1:
            raise ConfigError("period_tol", self.period_tol, "a fraction in (0, 1)")
        if not _int(self.decoder_iters):
            raise ConfigError("decoder_iters", self.decoder_iters, "an integer >= 0")


@dataclass
class Explore:
    """Iteration 0 of the learning loop: replays with random phase steps in the interval's (floor, floor +
    eps_theta], that F sees varied actions before its first fit."""

    runs: int = 2
    # seconds of walking per exploration run (null: regen.duration_s)
    duration_s: float | None = None
    # each random step held for this many control steps (1: a new one every step)
    hold_steps: int = 1
    # the random steps' eps_theta (null: the largest eps_theta of the optimisers run, so a run of one
    # optimiser explores as a run of both does only when their eps agree)
    eps_theta: float | None = None
    # for the latent optimiser's F only: replays that also move the latent point at random inside its tube
    # around the curve (0: F(z) sees only on-curve postures before its first iteration)
    latent_runs: int = 0
    # hold_steps for the latent optimiser's F (null: hold_steps); another value gives that F exploration runs
    # of its own (explore_l0, ...; and at each faster gait), the phase optimiser's F keeping explore0, ...
    latent_hold_steps: int | None = None

    def check(self) -> None:
        for key in ("runs", "latent_runs"):
            if not _int(getattr(self, key)):
                raise ConfigError(key, getattr(self, key), "an integer >= 0")
        if not _int(self.hold_steps, 1):
            raise ConfigError("hold_steps", self.hold_steps, "an integer >= 1")
        if self.latent_hold_steps is not None and not _int(self.latent_hold_steps, 1):
            raise ConfigError("latent_hold_steps", self.latent_hold_steps,
                              "an integer >= 1, or null (hold_steps)")
        if self.duration_s is not None and not (is_number(self.duration_s) and self.duration_s > 0):
            raise ConfigError("duration_s", self.duration_s, "null or a positive number of seconds")
        e = self.eps_theta
        if e is not None and not (is_number(e) and 0 < e < 2 * math.pi):
            raise ConfigError("eps_theta", e, "null (the largest eps_theta of regen.optimisers) or a number "
                              "in the open interval (0, 2 pi)")

    def hold_of(self, kind: str) -> int:
        """The hold of optimiser ``kind``'s exploration: hold_steps, or for latent3d latent_hold_steps where
        set."""
        if kind == "latent3d" and self.latent_hold_steps is not None:
            return int(self.latent_hold_steps)
        return int(self.hold_steps)


@dataclass
class Cycle:
    """The faster gaits' cycle search for the latent optimiser (:mod:`hoapexp.regen.optimise.cycle`): a new
    closed curve and its pace, found by walking candidates in MuJoCo (each the window's
    regen.speedup.duration_s); the latent optimiser then learns F and optimises each step around it.
    ``enabled`` false: the latent optimiser follows the recorded curve."""

    enabled: bool = True
    # the Fourier harmonics of the curve's deformation (1: the cycle's two steps changed oppositely, which
    # steers; 2: alike)
    harmonics: list[int] = field(default_factory=lambda: [1, 2])
    generations: int = 16
    population: int = 8
    # the first generation's spread of each offset, a fraction of the curve's mean radius
    spread: float = 0.15
    # a straight walk: its heading changes by at most this over the window (a candidate's walk stops at three
    # times this)
    max_heading_deg: float = 15.0

    def check(self) -> None:
        if not isinstance(self.enabled, bool):
            raise ConfigError("enabled", self.enabled, "true or false")
        self.build()

    def build(self):
        from hoapexp.regen.optimise.cycle import CycleSearch

        return CycleSearch(list(self.harmonics), self.generations, self.population, self.spread,
                           self.max_heading_deg)


@dataclass
class Speedup:
    """The faster gaits: the cycle period divided by each factor, an exploration run and ``iterations``
    learning iterations at each."""

    factors: list[float] = field(default_factory=lambda: [1.5, 2.0, 3.0])
    # the interval's lower end at the faster gaits, as a fraction of the faster phase step (null:
    # regen.phase_floor). Its upper end stays (phase_floor + eps_theta / step) x the faster step. A low floor
    # lets the optimiser slow a gait that is too fast to walk (paper 2: "skip" or hold actions)
    floor: float | None = None
    duration_s: float | None = None
    iterations: int = 1
    # settings of each optimiser at the faster gaits, over its 1x settings, e.g. phase: {horizon: 30,
    # rollout_rate: held}: a long horizon that keeps each candidate's rate shows where a rate leads
    phase: dict[str, Any] = field(default_factory=dict)
    latent3d: dict[str, Any] = field(default_factory=dict)
    # cost terms at the faster gaits, by optimiser, merged over regen.cost (a term set to null is dropped)
    cost: ByOptimiser = field(default_factory=ByOptimiser)
    cycle: Cycle = field(default_factory=Cycle)
    # measure the pattern generator's ceiling (hoapexp.gait.ceiling: a sweep of about 70 simulated walks,
    # a stage of the cache, once per robot and gait) and give each speed as a fraction of it
    ceiling: bool = True

    def check(self, phase_floor: float) -> None:
        if not all(is_number(k) and k > 0 for k in self.factors):
            raise ConfigError("factors", list(self.factors), "a list of positive factors")
        f = self.floor
        if f is not None and not (is_number(f) and 0 <= f <= phase_floor):
            raise ConfigError("floor", f, f"null or a fraction in [0, regen.phase_floor = {phase_floor}] of "
                              "the faster phase step")
        if self.duration_s is not None and not (is_number(self.duration_s) and self.duration_s > 0):
            raise ConfigError("duration_s", self.duration_s, "null or a positive number of seconds")
        if not _int(self.iterations, 1):
            raise ConfigError("iterations", self.iterations, "an integer >= 1")
        if not isinstance(self.ceiling, bool):
            raise ConfigError("ceiling", self.ceiling, "true or false")
        try:
            self.cycle.check()
        except ConfigError as exc:
            raise _prefixed("cycle", exc) from None


@dataclass
class Regen:
    """``task=regen`` (``+experiment=walk_opt``): replay an action, learn F, optimise the walk."""

    # null: run the segmentation (data/reducer/segmenter) inline into <run>/segmentation; or a folder with
    # models.npz and latent.npz of a finished segmentation run
    segmentation_run: str | None = None
    # null: the action matched to "walk" (else the one with the most frames); an action id; or the behaviour
    # an action is matched to (e.g. side_step_right)
    action: Any = None
    # seconds of walking per run (after a blend_s blend from home)
    duration_s: float = 20.0
    blend_s: float = 1.0
    # how a run sets off before the phase moves: home (blend from home into the curve's posture nearest
    # it) or recorded (blend into the recording's own setting-off of the action and play its commands, the
    # phase taking over at its first steady cycle: hoapexp.regen.replay.action.recorded_start, so the
    # cycle starts with the momentum it was recorded with); null: the robot's default, recorded where the
    # robot's gait is planned with its whole-body dynamics (its spec's whole_body: the G1), else home
    start: str | None = None
    control_dt: float = 0.01
    # the joint speed limit on the servo targets, rad/s; null: the robot's (its spec's max_joint_speed)
    max_joint_speed: float | None = None
    # learning iterations of each optimiser (fit F on every run so far, run the optimised walk, add it)
    iterations: int = 3
    # the learning's seed: the exploration runs' random steps and F's fits (k-means, bootstrap; where
    # sensorimotor.seed is null). null: the run's seed. The walk itself (the session, the segmentation, the
    # re-timed curve) follows the run's seed, so regen.seed=N varies the learning on one walk
    seed: int | None = None
    # lower end of the phase interval, as a fraction of the action's own phase step (0: the papers')
    phase_floor: float = 0.8
    # the optimisers that run, each with its settings at optimisers.<kind> (conf/optimiser)
    optimisers: list[str] = field(default_factory=lambda: list(OPTIMISERS))
    # the objective of each optimiser: named cost terms (the cost group, conf/cost)
    cost: ByOptimiser = field(default_factory=ByOptimiser)
    # compare the optimiser with its dense grid every this many steps (0: never)
    check_every: int = 20
    # frames of the walks side by side (offscreen MuJoCo in software: slow)
    frames: bool = False
    n_frames: int = 4
    # decode latent points into the servo commands that produced the measured postures (ridge fit on the
    # action's frames of the recording, when it has q_cmd), not into the measured angles, which lag them
    command_decoder: bool = True
    # the optimisers' walks (and their F's exploration) carry the stabiliser group's feedback, so that F
    # learns the stabilised loop (false: the stabilised replay is only a peer; it needs stabiliser=...)
    stabilise_optimisers: bool = False
    retime: Retime = field(default_factory=Retime)
    explore: Explore = field(default_factory=Explore)
    speedup: Speedup = field(default_factory=Speedup)

    def check(self) -> None:
        """Each value's range (ConfigError naming the key under ``regen``'s own fields)."""
        self._check_own()
        for name, part in (("retime", self.retime), ("explore", self.explore)):
            try:
                part.check()
            except ConfigError as exc:
                raise _prefixed(name, exc) from None
        try:
            self.speedup.check(self.phase_floor)
        except ConfigError as exc:
            raise _prefixed("speedup", exc) from None

    def _check_own(self) -> None:
        if self.seed is not None and not _int(self.seed):
            raise ConfigError("seed", self.seed, "null (the run's seed) or an integer >= 0")
        self._check_choices()
        self._check_numbers()

    def _check_choices(self) -> None:
        bad = [o for o in self.optimisers if o not in OPTIMISERS]
        if bad:
            raise ConfigError("optimisers", bad[0], "a list of: " + ", ".join(OPTIMISERS))
        if self.start not in (None, *STARTS):
            raise ConfigError("start", self.start, "null (the robot's default), " + " or ".join(STARTS))
        a = self.action
        if a is not None and not (_int(a) or (isinstance(a, str) and a)):
            raise ConfigError("action", a, "null (the walk), an action id >= 0, or a behaviour's name")

    def _check_numbers(self) -> None:
        for key in ("duration_s", "control_dt", "max_joint_speed"):
            if not (is_number(getattr(self, key)) and getattr(self, key) > 0):
                if key == "max_joint_speed" and self.max_joint_speed is None:
                    continue
                raise ConfigError(key, getattr(self, key), "a positive number" + (
                    ", or null (the robot's)" if key == "max_joint_speed" else ""))
        if not (is_number(self.blend_s) and self.blend_s >= 0):
            raise ConfigError("blend_s", self.blend_s, "a number of seconds >= 0")
        for key, low in (("iterations", 1), ("check_every", 0)):
            if not _int(getattr(self, key), low):
                raise ConfigError(key, getattr(self, key), f"an integer >= {low}")
        if not (is_number(self.phase_floor) and self.phase_floor >= 0):
            raise ConfigError("phase_floor", self.phase_floor, "a fraction >= 0 of the action's phase step")


def learning_seed(s: Regen, run_seed: int) -> int:
    """The learning's seed: ``regen.seed`` where set, else the run's."""
    return int(run_seed if s.seed is None else s.seed)


def register() -> None:
    """Register :class:`Regen` with Hydra's ConfigStore as ``regen_schema`` (package ``regen``), the node
    the primary config's defaults put first under ``regen``."""
    from hydra.core.config_store import ConfigStore

    ConfigStore.instance().store(name="regen_schema", node=Regen, package="regen")


def _unknown_keys(node, cls, at: str) -> None:
    """ConfigError for a key the schema lacks (one added with ``+`` on the command line slips past Hydra)."""
    import dataclasses

    fields = {f.name: f for f in dataclasses.fields(cls)}
    for k in node.keys():
        if k not in fields:
            raise ConfigError(f"{at}.{k}", node[k], "no such key; keys here: " + ", ".join(fields))
        sub = fields[k].default_factory if fields[k].default_factory is not dataclasses.MISSING else None
        if sub is not None and dataclasses.is_dataclass(sub) and OmegaConf.is_dict(node[k]):
            _unknown_keys(node[k], sub, f"{at}.{k}")


def settings(cfg: DictConfig) -> Regen:
    """The composed ``cfg.regen`` as :class:`Regen`, every value checked (ConfigError naming
    ``regen.<key>``)."""
    node = cfg.get("regen")
    if node is None:
        return Regen(max_joint_speed=_robot_joint_speed(cfg), start=_robot_start(cfg))
    if not OmegaConf.is_config(node):
        node = OmegaConf.create(node)
    _unknown_keys(node, Regen, "regen")
    try:
        merged = OmegaConf.merge(OmegaConf.structured(Regen), node)
    except Exception as exc:  # noqa: BLE001 - OmegaConf's message names the key
        first = str(exc).splitlines()[0]
        raise ConfigError("regen", "...", first) from None
    s: Regen = OmegaConf.to_object(merged)
    try:
        s.check()
    except ConfigError as exc:
        raise _prefixed("regen", exc) from None
    if s.max_joint_speed is None:
        s.max_joint_speed = _robot_joint_speed(cfg)
    if s.start is None:
        s.start = _robot_start(cfg)
    return s


def _robot(cfg: DictConfig):
    """The :class:`~hoapexp.robot.registry.RobotSpec` named by ``cfg.robot``."""
    from hoapexp.robot.registry import get_robot

    robot = cfg.get("robot") or {}
    return get_robot(str(robot.get("name", "hoap2")))


def _robot_start(cfg: DictConfig) -> str:
    """The robot's ``regen.start``: recorded where its plan uses its whole-body dynamics, else home."""
    return "recorded" if _robot(cfg).whole_body else "home"


def _robot_joint_speed(cfg: DictConfig) -> float:
    """The robot's joint speed limit (its spec's ``max_joint_speed``), the robot named by ``cfg.robot``."""
    return float(_robot(cfg).max_joint_speed)

"""Config checks that run before any work: unknown group options, misspelled keys, bad values.

Hydra's own messages for these are several lines long and do not say what is allowed; these checks turn each
into one :class:`~hoapexp.errors.ConfigError` naming the key, the value and what is allowed.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from hoapexp.components import check_component, instantiate_checked  # noqa: F401 - re-exported
from hoapexp.errors import ConfigError, ExtraError, HoapexpError, is_path, require, require_number
from hoapexp.paths import CONF_DIR
from hoapexp.tasks.registry import TASKS, get_task  # noqa: F401 - TASKS re-exported

#: component groups, instantiated by the runner
GROUPS = ("robot", "data", "preprocess", "reducer", "segmenter", "sensorimotor", "optimiser", "stabiliser")
#: groups whose options are composed as named nodes under a mapping, not at the group's own key
#: (``optimiser@optimisers.phase``: each of the walk study's optimisers)
MAPPED = {"optimiser": "optimisers"}
#: flags of Hydra's command line that take no check
_HYDRA_FLAGS = {"--multirun", "-m", "--cfg", "-c", "--help", "-h", "--hydra-help", "--info", "-i",
                "--resolve", "--version", "--package", "-p", "--config-dir", "-cd", "--config-name", "-cn",
                "--config-path", "-cp", "--experimental-rerun", "--shell-completion", "-sc"}


_SUBMITIT = ("hydra_plugins.hydra_submitit_launcher", "Hydra's submitit launcher (SLURM)")
#: the Hydra plugins of the ``cluster`` extra: (Hydra config group, option) -> (the plugin's module, what)
PLUGINS = {
    ("hydra/launcher", "ray"): ("hydra_plugins.hydra_ray_launcher", "Hydra's Ray launcher"),
    ("hydra/launcher", "slurm"): _SUBMITIT,
    ("hydra/launcher", "submitit_slurm"): _SUBMITIT,
    ("hydra/launcher", "submitit_local"): _SUBMITIT,
    ("hydra/sweeper", "optuna"): ("hydra_plugins.hydra_optuna_sweeper", "Hydra's Optuna sweeper"),
}


def plugin_installed(module: str) -> bool:
    """Whether a Hydra plugin's module can be imported (found, not imported)."""
    import importlib.util

    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def preset_plugins(name: str, conf_dir: Path = CONF_DIR, seen: frozenset = frozenset()
                   ) -> list[tuple[str, str]]:
    """The (Hydra group, option) pairs a preset ``+experiment=name`` chooses through its defaults (``override
    /hydra/sweeper: optuna``), with those of the presets it builds on."""
    path = conf_dir / "experiment" / f"{name}.yaml"
    if name in seen or not path.is_file():
        return []
    out: list[tuple[str, str]] = []
    for entry in OmegaConf.load(path).get("defaults") or []:
        if isinstance(entry, str):
            out += preset_plugins(entry, conf_dir, seen | {name})
            continue
        for key, option in entry.items():
            group = str(key).replace("override", "").strip().lstrip("/")
            if group.startswith("hydra/"):
                out.append((group, str(option)))
    return out


def missing_extras(overrides: Iterable[str], installed: Callable[[str], bool] = plugin_installed
                   ) -> ExtraError | None:
    """The first Hydra plugin the overrides ask for (``hydra/launcher=ray``, ``hydra/sweeper=optuna`` or a
    preset that chooses one) that is not installed, as the error to raise; None when all are there."""
    for a in overrides:
        key, _, value = a.partition("=")
        key = key.lstrip("+~")
        for option in value.split(","):
            wanted = [(key, option)] if key.startswith("hydra/") else \
                [(g, o) for g, o in preset_plugins(option)] if key == "experiment" else []
            for group, opt in wanted:
                module, what = PLUGINS.get((group, opt), (None, ""))
                if module is not None and not installed(module):
                    via = "" if key.startswith("hydra/") else f" (it uses {group}={opt})"
                    return ExtraError(f"{a}{via}", what, "cluster")
    return None


def group_options(group: str, conf_dir: Path = CONF_DIR) -> list[str]:
    """The options of a config group: the yaml files in ``conf/<group>/``."""
    return sorted(p.stem for p in (conf_dir / group).glob("*.yaml"))


def listed_groups(conf_dir: Path = CONF_DIR) -> list[str]:
    """The config groups a user chooses options of: the component groups in the runner's order, then the
    other folders of ``conf/`` (the presets and Hydra's own left out)."""
    found = sorted(p.name for p in conf_dir.iterdir() if p.is_dir() and p.name not in ("experiment", "hydra"))
    return [g for g in GROUPS if g in found] + [g for g in found if g not in GROUPS]


def groups_help(conf_dir: Path = CONF_DIR) -> str:
    """The help's lines of config groups and their options, from the config tree."""
    import textwrap

    return "\n".join(textwrap.fill(", ".join(group_options(g, conf_dir)) + _where(g), width=110,
                                   initial_indent=f"  {g:<14}", subsequent_indent=" " * 16)
                     for g in listed_groups(conf_dir))


def _where(group: str) -> str:
    """Where a group of :data:`MAPPED` puts its options (nothing for the others)."""
    return f" (each at {MAPPED[group]}.NAME)" if group in MAPPED else ""


def groups_markdown(conf_dir: Path = CONF_DIR) -> str:
    """The README's paragraph of config groups and their options, from the config tree."""
    import textwrap

    text = "Config groups (`conf/`, a yaml file per option): " + ", ".join(
        f"`{g}` ({', '.join(group_options(g, conf_dir))}{_where(g).replace(' (', '; ').rstrip(')')})"
        for g in listed_groups(conf_dir)) + "."
    return textwrap.fill(text, width=110, break_long_words=False, break_on_hyphens=False)


#: the lines around the README's config groups
README_START = "<!-- config groups: python -m hoapexp.config_check --readme writes them from conf/ -->"
README_END = "<!-- end of config groups -->"


def register_help() -> None:
    """The resolver ``${hoapexp.groups:}`` of the help template (``conf/config.yaml``)."""
    OmegaConf.register_new_resolver("hoapexp.groups", groups_help, replace=True)


def _split_args(argv: Iterable[str]) -> tuple[list[str], bool]:
    """Overrides of a command line (flags and their values dropped) and whether it is a --multirun."""
    overrides, multirun, skip = [], False, False
    for a in argv:
        if skip:
            skip = False
            continue
        if a in ("--multirun", "-m"):
            multirun = True
        elif a in ("--cfg", "-c", "--package", "-p", "--config-dir", "-cd", "--config-name", "-cn",
                   "--config-path", "-cp", "--info", "-i", "--experimental-rerun", "--shell-completion",
                   "-sc"):
            skip = a not in ("--info", "-i")
        elif a.startswith("-"):
            continue
        else:
            overrides.append(a)
    return overrides, multirun


def precheck_command_line(argv: list[str]) -> None:
    """Compose the command line's config (each sweep value in turn) and check it; raise ConfigError."""
    from hydra.core.override_parser.overrides_parser import OverridesParser

    overrides, _ = _split_args(argv)
    if any(a in ("--help", "-h", "--hydra-help", "--version", "--shell-completion", "-sc") for a in argv):
        return
    missing = missing_extras(overrides)
    if missing is not None:  # Hydra would say only "Could not find 'hydra/sweeper/optuna'"
        raise missing
    # a config folder of the user's own (--config-dir): Hydra composes it, and the run checks the result
    if any(a.split("=")[0] in ("--config-dir", "-cd", "--config-path", "-cp", "--config-name", "-cn")
           for a in argv):
        return
    try:
        parsed = OverridesParser.create().parse_overrides(overrides)
    except Exception as exc:  # Hydra's grammar error: say which argument
        raise ConfigError("command line", " ".join(overrides), f"Hydra override syntax ({exc})") from None
    base, sweeps = _base_and_sweeps(parsed)
    combos = [base]
    for prefix, key, vals in sweeps:
        for v in vals[1:]:
            combos.append([f"{prefix}{key}={v}" if a.split("=")[0].lstrip("+~") == key else a for a in base])
    for ov in combos:
        cfg = compose(ov)
        check_config(cfg)


def _base_and_sweeps(parsed) -> tuple[list[str], list[tuple[str, str, list[str]]]]:
    """The overrides with each sweep at its first value, and each sweep's (prefix, key, values); a group's
    options checked (robot=..., +experiment=..., every value of a sweep)."""
    base: list[str] = []
    sweeps: list[tuple[str, str, list[str]]] = []
    for o in parsed:
        key = o.key_or_group
        prefix = {"ADD": "+", "FORCE_ADD": "++", "DEL": "~"}.get(o.type.name, "")
        if key.startswith(("hydra.", "hydra/")) or key == "hydra":  # Hydra's own (launchers, sweepers)
            continue
        group = key.split("@")[0]
        is_group = "." not in group and (CONF_DIR / group).is_dir()
        if o.is_sweep_override():
            values = _sweep_values(o, group if is_group else None)
            sweeps.append((prefix, key, values))
            base.append(f"{prefix}{key}={values[0]}")
        else:
            base.append(o.input_line)
            values = [] if o.value() is None and prefix == "~" else [o.get_value_element_as_str()]
        if is_group:
            allowed = group_options(group)
            for v in values:
                if v not in allowed:
                    raise ConfigError(group, v, "one of: " + ", ".join(allowed))
    return base, sweeps


def _sweep_values(o, group: str | None) -> list[str]:
    """A sweep override's values; a ``glob(...)`` of a config group: the group's options it matches."""
    from hydra.core.override_parser.types import Glob

    value = o.value()
    if isinstance(value, Glob):
        if group is None:
            raise ConfigError(o.key_or_group, o.input_line, "glob(...) sweeps a config group's options")
        vals = value.filter(group_options(group))
        if not vals:
            raise ConfigError(group, o.input_line,
                              "a glob matching options of: " + ", ".join(group_options(group)))
        return vals
    return list(o.sweep_string_iterator())


def compose(overrides: list[str], hydra_config: bool = False) -> DictConfig:
    """Compose the project config (``conf/``) with overrides (``hydra_config``: with Hydra's own node);
    Hydra's errors as one ConfigError."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra

    from hoapexp.regen.study.settings import register

    register()
    register_help()
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(version_base="1.3", config_dir=str(CONF_DIR), job_name="hoapexp"):
            return hydra_compose(config_name="config", overrides=overrides, return_hydra_config=hydra_config)
    except Exception as exc:
        raise _explain_compose_error(exc, overrides) from None
    finally:
        GlobalHydra.instance().clear()


def _explain_compose_error(exc: Exception, overrides: list[str]) -> HoapexpError:
    msg = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
    full = str(exc)
    for ov in overrides:
        key = ov.split("=")[0].lstrip("+~")
        if f"'{key}'" in full and ("not in struct" in full or "Could not override" in full):
            return _unknown_key(key, ov.split("=", 1)[-1], overrides)
    # a value of the wrong type for the typed regen schema: the key and OmegaConf's reason
    if "Error merging override" in msg:
        key_line = msg.split("Error merging override", 1)[1].strip()
        cause = str(exc.__cause__ or "").strip().splitlines()
        why = cause[0] if cause else "a value of the key's type"
        key, _, value = key_line.partition("=")
        return ConfigError(key.lstrip("+~"), value, why)
    return ConfigError("command line", " ".join(overrides), msg)


def _unknown_key(key: str, value: str, overrides: list[str]) -> ConfigError:
    """A key the composed config lacks: a mapping given a key it lacks (how to add one), a key of another
    option of the group (which option has it), or a misspelling (the near key and the keys there)."""
    parent, _, leaf = key.rpartition(".")
    head = key.split(".")[0]
    if head in MAPPED or key.startswith("regen.latent"):  # the optimisers: optimisers.phase, ...
        group = head if head in MAPPED else "optimiser"
        rest = [o for o in overrides if o.split("=")[0].lstrip("+~").split(".")[0].split("@")[0] != head
                and not o.split("=")[0].lstrip("+~").startswith("regen.latent")]
        names = _keys_at(MAPPED[group], rest) or []
        where = f"each {group} option is composed at {MAPPED[group]}.NAME (" + ", ".join(
            f"{MAPPED[group]}.{k}" for k in names) + ")"
        if key == head:
            return ConfigError(key, value, f"no such group choice: {where}; regen.optimisers=[...] names "
                               "those that run")
        return ConfigError(key, value, f"no such key: {where}, e.g. "
                           f"{MAPPED[group]}.{names[0] if names else 'NAME'}.{leaf}=...")
    at = _keys_at(parent, overrides)
    if at is None and "." in parent:  # the parent is no mapping either: the first part that is wrong
        return _unknown_key(parent, value, overrides)
    allowed = at or []
    inner = _keys_at(key, overrides) if leaf in allowed else None
    if inner is not None:
        keys = f" with the keys {', '.join(inner)}" if inner else " (empty here)"
        return ConfigError(key, value, f"a mapping{keys}: add a key with +{key}.NAME=VALUE, or give the "
                           f"whole mapping with ++{key}={{...}}")
    owners = _options_with(parent, leaf)
    if owners and leaf not in allowed:
        group, choice = _group_at(parent)
        chosen = _chosen(choice, overrides)
        have = ", ".join(f"{choice}={o}" for o in owners)
        return ConfigError(key, value, f"a key of {have}, not of {choice}={chosen} chosen here: choose "
                           f"{choice}={owners[0]} first")
    close = difflib.get_close_matches(leaf, allowed, n=1)
    hint = f"no such key; did you mean {parent + '.' if parent else ''}{close[0]}? " if close else \
        "no such key; "
    return ConfigError(key, value, hint + "keys here: " + ", ".join(allowed)
                       + f" (use +{key}=... to add a new key on purpose)")


def _group_at(parent: str) -> tuple[str | None, str]:
    """The config group whose option is composed at ``parent`` and the key that chooses it
    (``segmenter`` -> segmenter, segmenter; ``peers.kernel_cpd`` -> segmenter, segmenter@peers.kernel_cpd);
    (None, parent) where no group's option is."""
    if parent in GROUPS and parent not in MAPPED:
        return parent, parent
    for group, mapping in MAPPED.items():
        if parent.startswith(mapping + ".") and parent.count(".") == 1:
            return group, f"{group}@{parent}"
    if parent.startswith("peers.") and parent.count(".") == 1:
        return "segmenter", f"segmenter@{parent}"
    return None, parent


def _options_with(parent: str, leaf: str) -> list[str]:
    """The options of the group composed at ``parent`` whose file has the key ``leaf``."""
    group, _ = _group_at(parent)
    if group is None or not (CONF_DIR / group).is_dir():
        return []
    return [o for o in group_options(group) if leaf in (OmegaConf.load(CONF_DIR / group / f"{o}.yaml") or {})]


def _chosen(choice: str, overrides: list[str]) -> str:
    """The option the overrides' config chooses with ``choice`` (``segmenter``, ``segmenter@peers.x``)."""
    keep = [o for o in overrides if "." not in o.split("=")[0].lstrip("+~").split("@")[0] or
            o.split("=")[0].lstrip("+~") == choice]
    try:
        return str(compose(keep, hydra_config=True).hydra.runtime.choices.get(choice, "?"))
    except HoapexpError:
        return "?"


def _keys_at(parent: str, overrides: list[str]) -> list[str] | None:
    """Keys of the composed config at ``parent`` (composing without the overrides at or below it); None
    where ``parent`` is not a mapping."""
    def below(o: str) -> bool:  # parent or a key under it; a group choice such as segmenter=cnlpca stays
        k = o.split("=")[0].lstrip("+~")
        return k.startswith(parent + ".") or (k == parent and parent not in GROUPS)

    keep = [o for o in overrides if not below(o)] if parent else []
    try:
        cfg = compose(keep)
    except HoapexpError:
        return None
    node = OmegaConf.select(cfg, parent) if parent else cfg
    if not isinstance(node, DictConfig):
        return None
    return sorted(str(k) for k in node.keys() if not str(k).startswith("_"))


def check_top_level(cfg: DictConfig) -> None:
    """The top-level values of ``conf/config.yaml``, each named as it is typed on the command line (``seed``,
    not the ``data.seed`` that takes its value). Raise ConfigError."""
    get_task(cfg.get("task"))  # an unknown task: one line listing the tasks
    seed = cfg.get("seed", 0)
    require(isinstance(seed, int) and not isinstance(seed, bool) and seed >= 0, "seed", seed,
            "an integer >= 0")
    for key in ("progress", "figures", "video"):
        value = cfg.get(key, False)
        require(isinstance(value, bool), key, value, "true or false")
    threads = cfg.get("threads", 1)
    require(isinstance(threads, int) and not isinstance(threads, bool) and threads >= 1, "threads", threads,
            "an integer >= 1")
    obj = cfg.get("objective")
    if obj is not None and not (isinstance(obj, str) and obj.strip()):
        raise ConfigError("objective", obj, "null or a dotted path into metrics.json (after_merge.f1_window)")
    tol = cfg.get("tolerance_s", 0.5)
    require_number("tolerance_s", tol, "a positive number of seconds", low=0.0)
    require(tol != 0, "tolerance_s", tol, "a positive number of seconds")
    cache = cfg.get("cache_dir")
    require(cache is None or cache == "" or is_path(cache), "cache_dir", cache,
            "null (the default folder), '' (no cache) or a folder path")
    check_baselines(cfg)


def check_baselines(cfg: DictConfig) -> None:
    """``baselines``: a list of keys of ``peers`` (each a composed segmenter config), each peer's config
    checked. Raise ConfigError."""
    baselines = cfg.get("baselines")
    peers = cfg.get("peers") or {}
    if not isinstance(peers, DictConfig | dict):
        raise ConfigError("peers", peers, "a mapping of peer segmenters, each a segmenter option composed at "
                          "peers.<name> (+segmenter@peers.NAME=OPTION)")
    allowed = ", ".join(map(str, peers))
    if baselines is not None and (isinstance(baselines, str) or not isinstance(baselines, Sequence)):
        raise ConfigError("baselines", baselines, "a list of peers, e.g. baselines=[barbic_pca,kernel_cpd] "
                          f"or baselines=[]; peers: {allowed}")
    for name in baselines or []:
        if name not in peers:
            hint = f"; another segmenter option as a peer: +segmenter@peers.{name}={name}" \
                if name in group_options("segmenter") else ""
            raise ConfigError("baselines", name, f"a key of peers: {allowed}{hint}")
        check_component(f"peers.{name}", peers[name])


def component_nodes(cfg: DictConfig, group: str) -> list[tuple[str, object]]:
    """(config path, node) of each option of ``group`` in ``cfg``: the group's own key, or for a group of
    :data:`MAPPED` every node under its mapping (``optimisers.phase``, ``optimisers.latent3d``)."""
    if group not in MAPPED:
        return [(group, cfg.get(group))]
    nodes = cfg.get(MAPPED[group])
    if not isinstance(nodes, DictConfig):
        raise ConfigError(MAPPED[group], nodes, f"a mapping of {group} options, each composed at "
                          f"{MAPPED[group]}.NAME (+{group}@{MAPPED[group]}.NAME=OPTION)")
    return [(f"{MAPPED[group]}.{k}", v) for k, v in nodes.items()]


def check_config(cfg: DictConfig) -> None:
    """Check the composed config: the top-level values, the task, each component's keys and values. Raise
    ConfigError."""
    check_top_level(cfg)  # first: the components take seed, progress and cache_dir from them
    for group in GROUPS:
        for key, node in component_nodes(cfg, group):
            if node is None:
                raise ConfigError(key, None, "a config group option: " + ", ".join(group_options(group)))
            check_component(key, node)
    get_task(cfg.get("task")).check(cfg)


if __name__ == "__main__":  # python -m hoapexp.config_check --readme: the README's config groups, rewritten
    import sys

    from hoapexp.paths import PROJECT_ROOT

    if sys.argv[1:] != ["--readme"]:
        sys.exit("usage: python -m hoapexp.config_check --readme")
    readme = PROJECT_ROOT / "README.md"
    text = readme.read_text()
    start, end = text.index(README_START) + len(README_START), text.index(README_END)
    readme.write_text(text[:start] + "\n" + groups_markdown() + "\n" + text[end:])

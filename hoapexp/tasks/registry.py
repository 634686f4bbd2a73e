"""The tasks a run can do (``task=...``), each with its run and its check of the composed config.

A task is named here by its module and functions and loaded when used, so the config checks and the app
reach every task without importing any of them up front (and no task module imports the app or the
checks back)."""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from omegaconf import DictConfig

from hoapexp.errors import ConfigError


@dataclass(frozen=True)
class Task:
    """``run(cfg, out_dir) -> dict`` and an optional ``check(cfg)`` (raising ConfigError), by name."""

    name: str
    module: str
    run_fn: str
    check_fn: str | None = None
    doc: str = ""

    def runner(self) -> Callable[[DictConfig, Path], dict]:
        return getattr(importlib.import_module(self.module), self.run_fn)

    def check(self, cfg: DictConfig) -> None:
        if self.check_fn:
            getattr(importlib.import_module(self.module), self.check_fn)(cfg)


_ALL = (
    Task("info", "hoapexp.tasks.info", "run_info", doc="load the robot, stand it on home, report"),
    Task("data", "hoapexp.tasks.data", "run_data", doc="make or load the recording, save and draw it"),
    Task("segment", "hoapexp.tasks.segment", "run_segment", doc="reduce, segment, merge, evaluate"),
    Task("regen", "hoapexp.tasks.regen", "run_regen", "check_regen", doc="replay, learn F, optimise a walk"),
)
REGISTRY: dict[str, Task] = {t.name: t for t in _ALL}
TASKS = tuple(REGISTRY)


def get_task(name: object) -> Task:
    """The registered task ``name``; ConfigError (one line, the tasks listed) otherwise."""
    if name not in REGISTRY:
        raise ConfigError("task", name, "one of: " + ", ".join(TASKS))
    return REGISTRY[str(name)]

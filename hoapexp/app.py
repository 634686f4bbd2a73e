"""The work of one run: ``run(cfg, out_dir)`` composes the components and does the configured task.

``@hydra.main`` in :mod:`hoapexp.__main__` is a thin shell around it; tests call it directly on a composed,
shrunk config with ``out_dir`` under ``tmp_path``.
"""

from __future__ import annotations

import logging
from contextlib import contextmanager
from pathlib import Path

from omegaconf import DictConfig

from hoapexp.cache import run_log
from hoapexp.config_check import check_config
from hoapexp.errors import ConfigError
from hoapexp.tasks.registry import get_task

log = logging.getLogger("hoapexp")


def run(cfg: DictConfig, out_dir: str | Path) -> dict:
    """Check the config (before any work), then run ``cfg.task``; return its results (also in out_dir)."""
    check_config(cfg)
    run_log(reset=True)  # the stages this run computes or reuses, for its metrics.json
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    task = cfg.task
    threads = int(cfg.get("threads", 1))
    with limited_threads(threads):
        result = get_task(task).runner()(cfg, out)
    log.info("results in %s", out.resolve())
    return result


def objective_value(metrics: dict, path: str | None) -> float | None:
    """The number at the dotted ``path`` of a run's results (``objective``: what a sweeper such as Optuna
    optimises); None without a path. NaN stands for a result that does not exist for this run (a walk that
    fell, say) and counts as a failed trial."""
    if not path:
        return None
    node: object = metrics
    for part in str(path).split("."):
        if isinstance(node, list) and part.lstrip("-").isdigit() and -len(node) <= int(part) < len(node):
            node = node[int(part)]
        elif isinstance(node, dict) and part in node:
            node = node[part]
        else:
            keys = ", ".join(sorted(map(str, node))[:12]) if isinstance(node, dict) else "none"
            raise ConfigError("objective", path, f"a number of the run's metrics.json; no '{part}' there "
                              f"(keys: {keys})")
    if node is None:
        return float("nan")
    if isinstance(node, bool) or not isinstance(node, int | float):
        raise ConfigError("objective", path, f"a number of the run's metrics.json, not {type(node).__name__}")
    return float(node)


@contextmanager
def limited_threads(n: int):
    """torch's and the BLAS libraries' thread pools limited to ``n`` for the run, restored after."""
    import torch
    from threadpoolctl import threadpool_limits

    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        with threadpool_limits(limits=n):
            yield
    finally:
        torch.set_num_threads(before)

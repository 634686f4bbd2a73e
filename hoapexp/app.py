"""The work of one run: ``run(cfg, out_dir)`` composes the components and does the configured task.

``@hydra.main`` in :mod:`hoapexp.__main__` is a thin shell around it; tests call it directly on a composed,
shrunk config with ``out_dir`` under ``tmp_path``.
"""

from __future__ import annotations

import logging
from contextlib import contextmanager
from pathlib import Path

from omegaconf import DictConfig

from hoapexp.config_check import check_config

log = logging.getLogger("hoapexp")


def run(cfg: DictConfig, out_dir: str | Path) -> dict:
    """Check the config (before any work), then run ``cfg.task``; return its results (also in out_dir)."""
    check_config(cfg)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    task = cfg.task
    threads = int(cfg.get("threads", 1))
    with limited_threads(threads):
        if task == "info":
            from hoapexp.tasks.info import run_info as fn
        elif task == "data":
            from hoapexp.tasks.data import run_data as fn
        elif task == "segment":
            from hoapexp.tasks.segment import run_segment as fn
        else:
            from hoapexp.tasks.regen import run_regen as fn
        result = fn(cfg, out)
    log.info("results in %s", out.resolve())
    return result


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

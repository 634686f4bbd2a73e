"""Turning a ``--multirun`` sweep's run folders into one table and one figure.

A sweep folder holds one sub-folder per job, each with ``.hydra/config.yaml`` (the composed config) and
``metrics.json`` (the run's results). :func:`collect` reads them; the study scripts in ``experiments/`` pick
the columns and draw the figure.
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from omegaconf import OmegaConf

from hoapexp.errors import DataError
from hoapexp.io import write_csv


def collect(sweep_dir: str | Path) -> list[tuple[dict, dict, Path]]:
    """(config, metrics, run folder) of each finished job in a sweep folder, in job order.

    Jobs without ``metrics.json`` (failed or still running) are skipped; none at all is an error.
    """
    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise DataError(str(sweep_dir), "no such sweep folder", "give the folder a --multirun wrote")
    runs = []
    for cfg_file in sorted(sweep_dir.glob("*/.hydra/config.yaml")):
        run = cfg_file.parent.parent
        m = run / "metrics.json"
        if not m.exists():
            continue
        cfg = OmegaConf.to_container(OmegaConf.load(cfg_file), resolve=False)
        runs.append((cfg, json.loads(m.read_text()), run))
    if not runs:
        raise DataError(str(sweep_dir), "no finished runs (no */.hydra/config.yaml with a metrics.json)")
    return runs


def failed(sweep_dir: str | Path) -> list[tuple[Path, str]]:
    """(run folder, error line) of each job of a sweep folder without ``metrics.json``: its ``error.txt``
    (a job that raised writes it) or a note that it did not finish."""
    out = []
    for cfg_file in sorted(Path(sweep_dir).glob("**/.hydra/config.yaml")):
        run = cfg_file.parent.parent
        if (run / "metrics.json").exists():
            continue
        err = run / "error.txt"
        line = err.read_text().strip().splitlines()[0] if err.is_file() and err.read_text().strip() else \
            "no metrics.json and no error.txt (still running, or stopped)"
        out.append((run, line))
    return out


def get(d: dict, dotted: str, default=None):
    """``d['a']['b']`` for ``'a.b'``; ``default`` where a key is missing."""
    for k in dotted.split("."):
        if not isinstance(d, dict) or k not in d:
            return default
        d = d[k]
    return d


def study_main(study, doc: str, argv: list[str] | None = None) -> int:
    """The command line of a sweep study: ``study(sweep_dir) -> (csv, png, text)``; exit 2 on bad input."""
    import argparse
    import sys

    from hoapexp.errors import HoapexpError

    ap = argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep_dir", type=Path, help="the folder a --multirun wrote")
    args = ap.parse_args(argv)
    try:
        csv_path, png, text = study(args.sweep_dir)
    except HoapexpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(text)
    print("(each column: docs/metrics.md, \"The sweep studies' tables\")")
    bad = failed(args.sweep_dir)
    if bad:
        print(f"{len(bad)} job(s) failed, left out of the table:")
        for run, line in bad:
            print(f"  {run.relative_to(args.sweep_dir)}: {line}")
    print(f"table: {csv_path}\nfigure: {png}")
    return 0


def table(runs, columns: dict[str, Callable[[dict, dict], object]]) -> list[list]:
    """One row per run: ``columns`` maps a column name to ``f(config, metrics)``."""
    return [[f(cfg, met) for f in columns.values()] for cfg, met, _ in runs]


def write_table(path: Path, header: list[str], rows: list[list]) -> str:
    """Write the table as CSV and return it as Markdown text (for the terminal and notes)."""
    from tabulate import tabulate

    write_csv(path, header, rows)
    return tabulate(rows, headers=header, floatfmt=".3f", tablefmt="github")

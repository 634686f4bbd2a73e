"""Study of a segmentation sweep: the swept segmenter setting against segments before and after merging,
cut precision and recall.

    python -m hoapexp +experiment=soccer_seg --multirun segmenter.merge_ratio=1.5,2,3,4
    python -m hoapexp +experiment=soccer_seg segmenter=cnlpca --multirun segmenter.alpha=0.02,0.05,0.1,0.2
    python experiments/seg_sweep.py outputs/multirun/<date>      # -> seg_sweep.csv, seg_sweep.png there

The swept setting is the segmenter key whose value differs between the jobs (the first, if several do).
"""

from __future__ import annotations

import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hoapexp.plots import save_figure  # noqa: E402
from hoapexp.study import collect, get, study_main, write_table  # noqa: E402

COLUMNS = {
    "segments_before": lambda c, m: get(m, "segmenter.n_before_merge"),
    "segments_after": lambda c, m: get(m, "segmenter.n_after_merge"),
    "actions": lambda c, m: get(m, "segmenter.n_actions"),
    "precision_before": lambda c, m: get(m, "before_merge.precision"),
    "recall_before": lambda c, m: get(m, "before_merge.recall"),
    "precision_after": lambda c, m: get(m, "after_merge.precision"),
    "recall_after": lambda c, m: get(m, "after_merge.recall"),
    "types_captured": lambda c, m: get(m, "after_merge.types_captured"),
    "seconds": lambda c, m: get(m, "segmenter.seconds"),
}


def swept_key(runs) -> str | None:
    """The first segmenter key whose value differs between the runs' configs."""
    first = runs[0][0].get("segmenter", {})
    for key in first:
        if len({repr(get(c, f"segmenter.{key}")) for c, _, _ in runs}) > 1:
            return key
    return None


def study(sweep_dir: Path) -> tuple[Path, Path, str]:
    runs = collect(sweep_dir)
    key = swept_key(runs)
    name = key or "job"
    columns = {name: (lambda c, m: get(c, f"segmenter.{key}")) if key else None, **COLUMNS}
    rows = [[get(c, f"segmenter.{key}") if key else i] + [f(c, m) for f in COLUMNS.values()]
            for i, (c, m, _) in enumerate(runs)]
    rows.sort(key=lambda r: (r[0] is None, r[0] if isinstance(r[0], int | float) else str(r[0])))
    text = write_table(sweep_dir / "seg_sweep.csv", list(columns), rows)
    col = {k: [r[i] for r in rows] for i, k in enumerate(columns)}
    x = col[name]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(10, 4))
    a1.plot(x, col["segments_before"], "o-", label="before merging")
    a1.plot(x, col["segments_after"], "s-", label="after merging")
    a1.set_xlabel(f"segmenter.{name}" if key else name)
    a1.set_ylabel("segments")
    a1.legend()
    for k, mark in (("precision_before", "o--"), ("recall_before", "s--"), ("precision_after", "o-"),
                    ("recall_after", "s-")):
        vals = [float("nan") if v is None else v for v in col[k]]
        a2.plot(x, vals, mark, label=k.replace("_", " "))
    a2.set_xlabel(f"segmenter.{name}" if key else name)
    a2.set_ylim(0, 1.05)
    a2.set_ylabel("cut precision / recall")
    a2.legend(fontsize=8)
    fig.suptitle(f"segmentation sweep: {sweep_dir}")
    fig.tight_layout()
    png = save_figure(fig, sweep_dir / "seg_sweep.png")
    return sweep_dir / "seg_sweep.csv", png, text


def main(argv: list[str] | None = None) -> int:
    return study_main(study, __doc__, argv)


if __name__ == "__main__":
    sys.exit(main())

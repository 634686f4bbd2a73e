"""Progress: a bar on a terminal only; elsewhere (a log file, a pipe) one log line per stage."""

from __future__ import annotations

import io
import logging
import sys

import numpy as np

from hoapexp.progress import StageLog, bars_shown, progress_bar
from hoapexp.reduce.nlpca import NLPCA


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_a_bar_only_on_a_terminal(monkeypatch):
    from tqdm import tqdm

    monkeypatch.setattr(sys, "stderr", io.StringIO())
    assert not bars_shown(True) and isinstance(progress_bar(range(3), progress=True), StageLog)
    monkeypatch.setattr(sys, "stderr", _Terminal())
    assert bars_shown(True) and not bars_shown(False)
    bar = progress_bar(range(3), progress=True, desc="x")
    assert isinstance(bar, tqdm)
    bar.close()


def test_off_a_terminal_a_stage_is_one_log_line_and_no_bar_frames(caplog, capsys):
    """NLPCA trained with progress on, stderr captured (not a terminal): no ``\\r`` frames, one line."""
    X = np.random.default_rng(0).normal(size=(200, 4))
    with caplog.at_level(logging.INFO, logger="hoapexp"):
        NLPCA(n_components=2, hidden=4, max_iter=40, progress=True).fit(X)
        list(progress_bar(range(5), desc="loop", unit="step", progress=True))
        list(progress_bar(range(5), desc="quiet", progress=False))
    err = capsys.readouterr().err
    assert "\r" not in err and "nlpca" not in err
    lines = [r.getMessage() for r in caplog.records]
    assert len([m for m in lines if m.startswith("nlpca: ")]) == 1 and "loss=" in lines[0]
    assert any(m.startswith("loop: 5 step in ") for m in lines)
    assert not any(m.startswith("quiet") for m in lines)

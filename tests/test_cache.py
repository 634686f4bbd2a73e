"""The stage cache: keys from config, inputs and code; computed once across processes; never half-read."""

from __future__ import annotations

import multiprocessing as mp
import subprocess
import sys
import time
from pathlib import Path

import pytest

from hoapexp import cache
from hoapexp.data.soccer import SESSION_CODE


def test_the_code_hash_follows_the_source(tmp_path, monkeypatch):
    pkg = tmp_path / "pkg_for_hash"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "gen.py").write_text("STEP = 0.03\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    before = cache.code_hash("pkg_for_hash")
    (pkg / "gen.py").write_text("STEP = 0.031\n")
    assert cache.code_hash("pkg_for_hash") != before
    assert cache.code_hash("pkg_for_hash.gen") != before  # one module of it too


def test_a_gait_line_invalidates_the_session_and_a_plot_does_not():
    files = {f for m in SESSION_CODE for f in cache._files(m)}
    names = {f.relative_to(Path(cache.__file__).parent).as_posix() for f in files}
    assert "gait/generator.py" in names and "data/soccer.py" in names and "sim/simulator.py" in names
    assert not any(n.startswith("plots/") for n in names)
    assert "sim/video.py" not in names


def _slow_square(args):
    root, x = args
    marker = Path(root) / "computed.txt"

    def compute():
        with open(marker, "a") as f:
            f.write("x\n")
        time.sleep(1.0)
        return x * x

    return cache.stage("square", cache.key_of("square", x), compute, root)


def test_a_stage_is_computed_once_and_then_reused(tmp_path):
    cache.run_log(reset=True)
    with mp.get_context("spawn").Pool(2) as pool:  # two jobs at once ask for the same stage
        assert pool.map(_slow_square, [(str(tmp_path), 7), (str(tmp_path), 7)]) == [49, 49]
    assert (tmp_path / "computed.txt").read_text().count("x") == 1
    assert _slow_square((str(tmp_path), 7)) == 49
    assert cache.run_log()[-1]["status"] == "reused"
    assert (tmp_path / "computed.txt").read_text().count("x") == 1
    assert not list(tmp_path.glob("stages/square/*.tmp"))


def test_a_damaged_entry_is_recomputed_and_the_cache_can_be_off(tmp_path):
    key = cache.key_of("square", 3)
    entry = tmp_path / "stages" / "square" / f"{key}.pkl"
    entry.parent.mkdir(parents=True)
    entry.write_bytes(b"\x80\x05half")  # a crash mid-write elsewhere
    assert cache.stage("square", key, lambda: 9, tmp_path) == 9
    assert cache.stage("square", key, lambda: -1, tmp_path) == 9  # the entry was rewritten whole
    assert cache.stage("square", key, lambda: 10, "") == 10 and cache.run_log()[-1]["status"] == "uncached"


def test_cache_list_and_clear(tmp_path):
    cache.stage("square", cache.key_of("square", 4), lambda: 16, tmp_path)
    run = [sys.executable, "-m", "hoapexp", "cache"]
    r = subprocess.run([*run, "list", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "1 entries" in r.stdout and "stages/square/" in r.stdout
    r = subprocess.run([*run, "clear", str(tmp_path)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "1 entries removed" in r.stdout
    assert cache.entries(tmp_path) == []
    r = subprocess.run([*run, "purge"], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "usage: hoapexp cache list|clear" in r.stdout


@pytest.mark.parametrize("reuse", [False, True])
def test_a_second_run_reuses_every_stage(tmp_path, reuse):
    from hoapexp.app import run
    from hoapexp.config_check import compose

    small = ["+experiment=soccer_seg", "data.steps_per_behaviour=4", "reducer.max_iter=150", "baselines=[]",
             "figures=false", "progress=false", f"cache_dir={tmp_path / 'cache'}"]
    first = run(compose(small), tmp_path / "a")
    assert [s["status"] for s in first["stages"]] == ["computed"] * 3
    if reuse:
        again = run(compose(small), tmp_path / "b")
        assert [(s["stage"], s["status"]) for s in again["stages"]] == [
            ("session", "reused"), ("reduce", "reused"), ("segment", "reused")]
        assert again["after_merge"] == first["after_merge"]
    else:  # another segmenter setting: the session and the reduction are reused, the segmentation is not
        other = run(compose([*small, "segmenter.merge_ratio=3.0"]), tmp_path / "c")
        assert [s["status"] for s in other["stages"]] == ["reused", "reused", "computed"]

"""The README's "Your own recordings": every example file it shows, written as it stands, loads through the
command it gives."""

from __future__ import annotations

import re
import shlex
from pathlib import Path

import numpy as np
import pytest

from hoapexp.components import instantiate_checked
from hoapexp.config_check import check_config, compose, precheck_command_line

README = Path(__file__).resolve().parents[1] / "README.md"


def _section(title: str) -> str:
    text = README.read_text()
    start = text.index(f"## {title}\n")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else None]


def _examples(section: str) -> tuple[dict[str, str], list[str]]:
    """(file name -> content) of each "`NAME`:" followed by a fenced block, and the python blocks."""
    files = {m.group(1): m.group(2) for m in re.finditer(r"^`([\w.]+)`:\n\n```\w*\n(.*?)^```", section,
                                                         re.M | re.S)}
    code = re.findall(r"^```python\n(.*?)^```", section, re.M | re.S)
    return files, code


@pytest.fixture
def examples(tmp_path, monkeypatch) -> Path:
    files, code = _examples(_section("Your own recordings"))
    assert {"recording.csv", "recording.labels.csv", "tiny.asf", "tiny_01.amc"} <= set(files)
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    monkeypatch.chdir(tmp_path)
    assert len(code) == 1
    exec(compile(code[0], "README.md", "exec"), {})  # writes recording.npz and recording.npy
    return tmp_path


def _load(preset: str, overrides: list[str]):
    """The recording the README's command would read: its config composed and checked, its data loaded."""
    args = [f"+experiment={preset}", *overrides]
    precheck_command_line(args)
    cfg = compose(args)
    check_config(cfg)
    return instantiate_checked("data", cfg.data).load()


def test_the_one_command_and_each_format_load_as_the_readme_shows(examples):
    section = _section("Your own recordings")
    command = re.search(r"```bash\n(hoapexp .*?)\n```", section).group(1)
    args = [a for a in shlex.split(command)[1:] if not a.startswith("[")]
    assert args[:3] == ["+experiment=segment_file", "data.path=FILE", "data.rate_hz=HZ"]
    labels = f"data.labels={examples / 'recording.labels.csv'}"
    csv = _load("segment_file", [f"data.path={examples / 'recording.csv'}", "data.rate_hz=100", labels])
    assert csv.joint_names == ["lleg_joint_3", "rleg_joint_3"] and csv.n_samples == 3
    assert csv.label_names == ["walk", "kick"] and list(csv.labels) == [0, 0, 1]
    own = _load("segment_file", [f"data.path={examples / 'recording.csv'}"])  # its t column gives the rate
    assert own.rate_hz == pytest.approx(100.0) and own.label_names == ["walk", "kick"]
    npz = _load("segment_file", [f"data.path={examples / 'recording.npz'}"])
    assert npz.q.shape == (1000, 2) and npz.rate_hz == pytest.approx(100.0)
    # the .npy's options as the README's comment gives them
    comment = re.search(r"# (data\.path=recording\.npy .*)$", section, re.M).group(1).split()
    npy = _load("segment_file", [f"data.path={examples / 'recording.npy'}", *comment[1:]])
    assert npy.joint_names == npz.joint_names and np.allclose(npy.q, npz.q)
    amc = _load("segment_mocap", [f"data.path={examples / 'tiny_01.amc'}"])
    assert amc.joint_names == ["lfemur_rx", "lfemur_ry", "lfemur_rz"] and amc.rate_hz == 120.0
    np.testing.assert_allclose(amc.q[0], np.deg2rad([-10, 2, 5]))


def test_the_config_groups_are_the_config_tree():
    """The README's list of config groups and their options is the one the config tree gives."""
    from hoapexp.config_check import README_END, README_START, groups_markdown

    text = README.read_text()
    block = text[text.index(README_START) + len(README_START):text.index(README_END)].strip()
    assert block == groups_markdown(), "README.md's config groups are stale: run python -m " \
        "hoapexp.config_check --readme"


def test_every_sweep_the_readme_shows_passes_the_checks():
    """Each ``hoapexp ... --multirun ...`` of the README composes and passes the config checks for every
    value it sweeps (the alpha sweep with the segmenter that has alpha)."""
    commands = re.findall(r"`(hoapexp [^`]*--multirun[^`]*)`", README.read_text())
    assert any("segmenter.alpha=" in c for c in commands), commands
    for command in commands:
        precheck_command_line(shlex.split(command)[1:])

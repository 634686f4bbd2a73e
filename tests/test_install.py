"""A built wheel, installed into a fresh virtual environment, runs from any folder: the configs and the
robot files ship inside the package."""

from __future__ import annotations

import os
import site
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("wheel")
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q",
                        "-w", str(out), str(REPO)], capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    (whl,) = out.glob("hoapexp-*.whl")
    return whl


def test_the_wheel_holds_the_configs_and_the_robot(wheel):
    names = set(zipfile.ZipFile(wheel).namelist())
    for f in ("hoapexp/conf/config.yaml", "hoapexp/conf/experiment/soccer_seg.yaml",
              "hoapexp/conf/experiment/segment_mocap.yaml", "hoapexp/conf/segmenter/curves.yaml",
              "hoapexp/robots/hoap2/hoap2.xml", "hoapexp/robots/hoap2/scene.xml"):
        assert f in names, f
    assert not any(n.startswith(("tests/", "benchmarks/", "conf/", "robots/")) for n in names)


@pytest.mark.slow
def test_a_fresh_environment_runs_the_cli_from_another_folder(wheel, tmp_path):
    """The wheel in a new venv (its dependencies borrowed from this environment through a path file, so that
    nothing is downloaded), then ``hoapexp --cfg job`` and the main job, shrunk, from a folder outside the
    checkout."""
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(venv)], check=True, timeout=300)
    py = venv / "bin" / "python"
    probe = "import sysconfig; print(sysconfig.get_paths()['purelib'])"
    purelib = Path(subprocess.run([str(py), "-c", probe], capture_output=True, text=True,
                                  check=True).stdout.strip())
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([sys.executable, "-m", "pip", "--python", str(py), "install", "--no-deps",
                        "--ignore-installed", "-q", str(wheel)], capture_output=True, text=True, timeout=600,
                       env=env)
    assert r.returncode == 0, r.stderr[-2000:]
    # then this environment's packages behind the wheel's (site dirs, so that their own .pth files run: pin's
    # cmeel prefix; an editable hoapexp there comes after the installed one)
    deps = sorted(p for p in {*site.getsitepackages(), sysconfig.get_paths()["purelib"]} if Path(p).is_dir())
    (purelib / "deps.pth").write_text("".join(f"import site; site.addsitedir({p!r})\n" for p in deps))
    work = tmp_path / "elsewhere"
    work.mkdir()
    cli = venv / "bin" / "hoapexp"
    r = subprocess.run([str(py), "-c", "import hoapexp, sys; print(hoapexp.__file__)"], cwd=work, env=env,
                       capture_output=True, text=True, timeout=120)
    assert str(venv) in r.stdout, (r.stdout, r.stderr)
    r = subprocess.run([str(cli), "+experiment=soccer_seg", "--cfg", "job"], cwd=work, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "CurveSegmenter" in r.stdout
    # the main job, shrunk (a short session, a short training), from the console script
    small = ["data.steps_per_behaviour=4", "reducer.max_iter=150", "baselines=[]", "progress=false",
             "figures=false", "hydra.run.dir=run"]
    r = subprocess.run([str(cli), "+experiment=soccer_seg", *small], cwd=work, env=env, capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    assert (work / "run" / "segments.csv").stat().st_size > 0 and (work / "run" / "metrics.json").is_file()


def test_a_broken_install_says_so_in_one_line(monkeypatch, tmp_path):
    import hoapexp.paths as paths
    from hoapexp.errors import InstallError

    paths.check_install()
    monkeypatch.setattr(paths, "CONF_DIR", tmp_path / "conf")
    with pytest.raises(InstallError, match=r"configs are missing .*conf/config.yaml not found.*reinstall"):
        paths.check_install()

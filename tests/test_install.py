"""The configs and the robot files sit at the checkout's top level (``conf/``, ``robots/``); a built wheel
carries them inside the package, and both a wheel in a fresh virtual environment and the editable install of
the checkout run the CLI from any folder."""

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
    # every module of the package (pyproject.toml lists the subpackages one by one)
    modules = {p.relative_to(REPO).as_posix() for p in (REPO / "hoapexp").rglob("*.py")}
    assert modules <= names, sorted(modules - names)[:5]


def test_the_checkout_holds_conf_and_robots_at_its_top():
    import hoapexp.paths as paths

    assert (REPO / "conf" / "config.yaml").is_file() and (REPO / "robots" / "hoap2" / "hoap2.xml").is_file()
    assert not (REPO / "hoapexp" / "conf").exists() and not (REPO / "hoapexp" / "robots").exists()
    if paths.PACKAGE_DIR == REPO / "hoapexp":  # the package of this checkout: it finds them there
        assert (paths.CONF_DIR, paths.ROBOTS_DIR) == (REPO / "conf", REPO / "robots")


def test_the_editable_install_runs_the_cli_from_another_folder(tmp_path):
    """The README's install (``pip install -e .`` in the clone) from a folder outside the checkout: the
    package comes from the clone and finds the configs at the clone's top."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    probe = "import hoapexp.paths as p; print(p.PACKAGE_DIR); print(p.CONF_DIR)"
    r = subprocess.run([sys.executable, "-c", probe], cwd=tmp_path, env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr[-2000:]
    package, conf = r.stdout.split()
    if Path(package) != REPO / "hoapexp":
        pytest.skip(f"this environment's hoapexp is not an editable install of {REPO} ({package})")
    assert Path(conf) == REPO / "conf"
    r = subprocess.run([sys.executable, "-m", "hoapexp", "+experiment=soccer_seg", "--cfg", "job"],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "CurveSegmenter" in r.stdout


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

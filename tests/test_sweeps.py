"""Sweeps beyond one machine: the Ray and SLURM (submitit, local executor) launchers, the Optuna sweeper, and
a failed job that leaves the others whole."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

REPO = Path(__file__).resolve().parents[1]


def _cli(*args: str, cwd: Path, timeout: float = 600) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hoapexp", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=timeout)


def _jobs(sweep: Path) -> list[Path]:
    return sorted(p.parent.parent for p in sweep.glob("*/.hydra/config.yaml"))


def _loops(path: Path) -> Path:
    t = np.arange(3000) / 100.0
    ph = 2 * np.pi * t
    np.savetxt(path, np.stack([np.sin(ph), np.cos(ph), np.sin(2 * ph)], 1), delimiter=",", header="a,b,c",
               comments="")
    return path


@pytest.mark.slow
def test_a_two_job_sweep_of_a_preset_through_a_local_ray(tmp_path, need_extra):
    need_extra("hydra_plugins.hydra_ray_launcher")
    sweep = tmp_path / "sweep"
    r = _cli("+experiment=segment_mocap", f"data.path={_loops(tmp_path / 'loops.csv')}", "data.rate_hz=100",
             "progress=false", "figures=false", "--multirun", "hydra/launcher=ray",
             "+hydra.launcher.ray.init.num_cpus=2", "+hydra.launcher.ray.init.include_dashboard=false",
             "seed=1,2", f"hydra.sweep.dir={sweep}", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    jobs = _jobs(sweep)
    assert len(jobs) == 2 and all((j / "segments.csv").is_file() for j in jobs)
    seeds = {yaml.safe_load((j / ".hydra" / "config.yaml").read_text())["seed"] for j in jobs}
    assert seeds == {1, 2}


@pytest.mark.parametrize("preset", ["soccer_seg", "segment_mocap", "segment_file", "walk_opt"])
def test_every_presets_launcher_gives_way_to_another(tmp_path, preset, need_extra):
    """The presets run two joblib jobs at a time; hydra/launcher=... replaces that launcher whole."""
    need_extra("hydra_plugins.hydra_ray_launcher")
    for launcher, target in (("", "JoblibLauncher"), ("hydra/launcher=ray", "RayLauncher"),
                             ("hydra/launcher=basic", "BasicLauncher")):
        args = [f"+experiment={preset}", "data.path=x.csv", *([launcher] if launcher else []), "--cfg",
                "hydra", "--package", "hydra.launcher"]
        if preset in ("soccer_seg", "walk_opt"):
            args.remove("data.path=x.csv")
        r = _cli(*args, cwd=tmp_path)
        assert r.returncode == 0, (launcher, r.stderr[-1500:])
        assert target in r.stdout, (launcher, r.stdout)
        assert ("n_jobs: 2" in r.stdout) == (launcher == "")


def test_the_slurm_preset_and_its_local_executor(tmp_path, need_extra):
    need_extra("hydra_plugins.hydra_submitit_launcher")
    r = _cli("hydra/launcher=slurm", "hydra.launcher.partition=gpu", "--cfg", "hydra", "--package",
             "hydra.launcher", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert "SlurmLauncher" in r.stdout and "partition: gpu" in r.stdout
    assert "cpus_per_task: 2" in r.stdout
    sweep = tmp_path / "sweep"
    r = _cli("--multirun", "hydra/launcher=submitit_local", "seed=1,2", f"hydra.sweep.dir={sweep}",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    assert len(_jobs(sweep)) == 2 and all((j / "robot_info.json").is_file() for j in _jobs(sweep))


def test_optuna_tunes_the_segmenter_on_a_labelled_recording(tmp_path, shared_dir, need_extra):
    need_extra("hydra_plugins.hydra_optuna_sweeper")
    trial = shared_dir / "data" / "cmu" / "4ch" / "86_07"
    sweep = tmp_path / "tune"
    r = _cli("+experiment=tune_segment", f"data.path={trial}.csv", "data.rate_hz=120",
             f"data.labels={trial}.labels.csv", "hydra.sweeper.n_trials=3", "hydra.sweeper.n_jobs=1",
             "progress=false", f"hydra.sweep.dir={sweep}", "--multirun", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    best = yaml.safe_load((sweep / "optimization_results.yaml").read_text())
    assert 0.0 <= best["best_value"] <= 1.0
    assert set(best["best_params"]) == {"segmenter.merge_ratio", "segmenter.transition_ratio",
                                        "segmenter.min_cycles"}
    assert len(_jobs(sweep)) == 3 and all((j / "metrics.json").is_file() for j in _jobs(sweep))


def test_a_failed_job_leaves_the_others_whole(tmp_path):
    good = _loops(tmp_path / "good.csv")
    sweep = tmp_path / "sweep"
    r = _cli("+experiment=segment_mocap", "data.rate_hz=100", "progress=false", "figures=false",
             f"hydra.sweep.dir={sweep}", "--multirun", f"data.path={good},{tmp_path / 'missing.csv'}",
             cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    ok, bad = sweep / "0", sweep / "1"
    assert (ok / "segments.csv").is_file() and (ok / "metrics.json").is_file()
    assert not (bad / "metrics.json").exists()
    assert "missing.csv: file not found" in (bad / "error.txt").read_text()
    r = subprocess.run([sys.executable, str(REPO / "experiments" / "seg_sweep.py"), str(sweep)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "1 job(s) failed, left out of the table:" in r.stdout and "1: " in r.stdout
    assert "file not found" in r.stdout

"""The Hydra app: every group option composes and instantiates; bad values give one clear line."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from omegaconf import OmegaConf

from hoapexp.config_check import (
    GROUPS,
    MAPPED,
    PLUGINS,
    check_component,
    check_config,
    compose,
    group_options,
    missing_extras,
    precheck_command_line,
    preset_plugins,
)
from hoapexp.errors import ConfigError

REQUIRED = {("data", "file"): ["data.path=x.csv", "data.rate_hz=100"]}


def _cli(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hoapexp", *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.mark.parametrize("group,option", [(g, o) for g in GROUPS for o in group_options(g)])
def test_every_group_option_composes_and_instantiates(group, option):
    at = f"{MAPPED[group]}.{option}" if group in MAPPED else group  # optimiser@optimisers.<kind>
    choice = f"{group}@{at}" if group in MAPPED else group
    cfg = compose([f"{choice}={option}", *REQUIRED.get((group, option), [])])
    obj = check_component(at, OmegaConf.select(cfg, at))
    assert obj is not None


@pytest.mark.parametrize("name", group_options("experiment"))
def test_every_experiment_preset_composes(name, need_extra):
    for group, option in preset_plugins(name):  # tune_*: the Optuna sweeper of the cluster extra
        if (group, option) in PLUGINS:
            need_extra(PLUGINS[group, option][0])
    cfg = compose([f"+experiment={name}"])
    assert cfg.task in ("info", "data", "segment", "regen")


def _main(monkeypatch, capsys, *args: str) -> tuple[int, list[str]]:
    """The console script in this process: its exit code and its stderr lines."""
    from hoapexp.__main__ import main

    monkeypatch.setattr(sys, "argv", ["hoapexp", *args])
    with pytest.raises(SystemExit) as e:
        main()
    return e.value.code, capsys.readouterr().err.strip().splitlines()


_PLUGINS = ("hydra_plugins.hydra_optuna_sweeper", "hydra_plugins.hydra_ray_launcher",
            "hydra_plugins.hydra_submitit_launcher")


@pytest.mark.parametrize("args,what", [
    (("+experiment=tune_segment", "data.path=x.csv", "data.rate_hz=120", "--multirun"),
     "+experiment=tune_segment (it uses hydra/sweeper=optuna) needs Hydra's Optuna sweeper"),
    (("+experiment=tune_walk", "--multirun"), "+experiment=tune_walk (it uses hydra/sweeper=optuna)"),
    (("--multirun", "hydra/launcher=ray", "seed=1,2"), "hydra/launcher=ray needs Hydra's Ray launcher"),
    (("--multirun", "hydra/launcher=slurm", "seed=1,2"), "hydra/launcher=slurm needs Hydra's submitit"),
    (("--multirun", "hydra/sweeper=optuna"), "hydra/sweeper=optuna needs Hydra's Optuna sweeper"),
])
def test_a_missing_extra_is_one_line_naming_it(args, what, monkeypatch, capsys):
    """Without the cluster extra's plugins (hidden here), a launcher, sweeper or preset that needs one says
    which extra to install, in one line, before Hydra starts."""
    for module in _PLUGINS:
        monkeypatch.setitem(sys.modules, module, None)  # import (and find_spec) now fail: not installed
    code, lines = _main(monkeypatch, capsys, *args)
    assert code == 2 and len(lines) == 1, lines
    assert lines[0].startswith(f"error: {what}") and 'pip install "hoapexp[cluster]"' in lines[0], lines


def test_the_extras_are_found_where_installed():
    assert missing_extras(["hydra/launcher=ray"], installed=lambda m: True) is None
    none = lambda m: False  # noqa: E731
    assert missing_extras(["hydra/launcher=local", "+experiment=soccer_seg"], installed=none) is None
    err = missing_extras(["+experiment=soccer_seg,tune_segment"], installed=none)
    assert err is not None and err.extra == "cluster" and "tune_segment" in str(err)


#: values a key of this name may hold as a string (a path or a dotted path): "abc" is not wrong for them
_STRINGS = {"data.path", "data.labels", "data.asf", "data.windows", "data.cache_dir", "cache_dir",
            "objective"}


def _bad_values(preset: list[str], prefix: str) -> list[tuple[str, str]]:
    """(key, bad value) for every key of the composed config at ``prefix`` ("data." or "": the top level,
    groups and the regen block left out): a list of numbers, and a word where a word is wrong."""
    cfg = compose(preset)
    node = cfg.data if prefix else cfg
    keys = [f"{prefix}{k}" for k in node if not str(k).startswith("_")
            and (prefix or k not in (*GROUPS, "regen", "cost", "hydra"))]
    return [(k, v) for k in keys for v in ("[1,2]", *(() if k in _STRINGS else ("abc",)))]


_PRESETS = {"file": ["+experiment=segment_file", "data.path=rec.csv", "data.rate_hz=100"],
            "soccer": ["+experiment=soccer_seg"]}
_WALK = [(p, k, v) for p in ("file", "soccer") for k, v in _bad_values(_PRESETS[p], "data.")]
_WALK += [("soccer", k, v) for k, v in _bad_values(_PRESETS["soccer"], "")]


@pytest.mark.parametrize("preset,key,value", _WALK)
def test_every_bad_data_and_top_level_value_is_one_line_naming_its_key(preset, key, value, monkeypatch,
                                                                        capsys):
    """Each key of either data source and each top-level value, given a value of the wrong type on the
    command line: one line naming the key as typed (``seed``, not the ``data.seed`` that takes its value),
    exit code 2, no traceback, before any work."""
    code, lines = _main(monkeypatch, capsys, *_PRESETS[preset], f"{key}={value}")
    assert code == 2 and len(lines) == 1, lines
    assert lines[0].startswith(f"error: config '{key}' = "), lines


def test_the_issue_cases_in_a_fresh_process(tmp_path):
    """A rate that is not a number, and seed=abc on a preset whose data takes the run's seed."""
    (tmp_path / "rec.csv").write_text("a,b\n1,2\n3,4\n")
    r = _cli("+experiment=segment_file", f"data.path={tmp_path / 'rec.csv'}", "data.rate_hz=fast",
             f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2 and r.stderr.strip().splitlines() == [
        "error: config 'data.rate_hz' = 'fast' is not allowed: a positive number of samples per second (or "
        "null: read from the file)"], r.stderr
    r = _cli("+experiment=soccer_seg", "seed=abc", f"hydra.run.dir={tmp_path / 'run'}")
    assert r.returncode == 2 and r.stderr.strip() == \
        "error: config 'seed' = 'abc' is not allowed: an integer >= 0", r.stderr
    assert not (tmp_path / "run").exists()


def test_unknown_robot_is_one_clear_line():
    r = _cli("robot=nosuchrobot")
    assert r.returncode == 2
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1, r.stderr
    assert "robot" in lines[0] and "nosuchrobot" in lines[0] and "hoap2" in lines[0]


def test_the_peers_are_segmenter_options_composed_at_peers():
    """Each peer is its segmenter option's config composed at peers.<name>, with the option file's values
    (${seed} and ${progress} the run's), settable from the command line; baselines names the peers that
    run."""
    from omegaconf import OmegaConf

    from hoapexp.paths import CONF_DIR

    cfg = compose(["+experiment=soccer_seg", "seed=3", "progress=false", "peers.kernel_cpd.pen=40"])
    assert list(cfg.baselines) == list(cfg.peers) == ["barbic_pca", "barbic_ppca", "barbic_gmm", "kernel_cpd"]
    for name in cfg.peers:
        root = OmegaConf.create({"seed": 3, "progress": False})
        root.node = OmegaConf.load(CONF_DIR / "segmenter" / f"{name}.yaml")
        want = OmegaConf.to_container(root.node, resolve=True)
        if name == "kernel_cpd":
            want["pen"] = 40
        assert OmegaConf.to_container(cfg.peers[name], resolve=True) == want, name
    cfg = compose(["+experiment=soccer_seg", "+segmenter@peers.cnlpca=cnlpca", "baselines=[cnlpca]"])
    assert cfg.peers.cnlpca._target_.endswith("CNLPCASegmenter")
    assert cfg.segmenter._target_.endswith("CurveSegmenter")
    check_config(cfg)
    with pytest.raises(ConfigError, match=r"'baselines' = 'cnlpca'.*\+segmenter@peers.cnlpca=cnlpca"):
        precheck_command_line(["+experiment=soccer_seg", "baselines=[cnlpca]"])
    with pytest.raises(ConfigError, match="did you mean peers.kernel_cpd.pen\\?"):
        precheck_command_line(["+experiment=soccer_seg", "peers.kernel_cpd.penn=3"])
    with pytest.raises(ConfigError, match="'peers.kernel_cpd.kernel' = 'x'"):
        precheck_command_line(["+experiment=soccer_seg", "peers.kernel_cpd.kernel=x"])


def test_misspelled_key_names_it_and_what_is_allowed():
    with pytest.raises(ConfigError) as e:
        precheck_command_line(["segmenter.alhpa=0.1"])
    assert "segmenter.alhpa" in str(e.value) and "did you mean segmenter.alpha?" in str(e.value)
    # the keys listed are those of the segmenter chosen on the command line, not the preset's
    with pytest.raises(ConfigError, match="did you mean segmenter.alpha\\? keys here: alpha,"):
        precheck_command_line(["+experiment=soccer_seg", "segmenter=cnlpca", "segmenter.alpa=0.1"])
    with pytest.raises(ConfigError, match="did you mean segmenter.merge_ratio\\?"):
        precheck_command_line(["+experiment=soccer_seg", "segmenter.merge_ration=3"])


def test_a_key_of_another_option_names_the_option_that_has_it(monkeypatch, capsys):
    """alpha is paper 1's incremental segmenter's (segmenter=cnlpca): on the curve segmenter's preset the
    error says so in one line, sweep or not."""
    with pytest.raises(ConfigError, match="'segmenter.alpha' = '0.1'.*a key of segmenter=cnlpca, not of "
                       "segmenter=curves chosen here: choose segmenter=cnlpca first"):
        precheck_command_line(["+experiment=soccer_seg", "segmenter.alpha=0.1"])
    with pytest.raises(ConfigError, match="a key of segmenter=curves, not of segmenter=cnlpca"):
        precheck_command_line(["+experiment=soccer_seg", "segmenter=cnlpca", "segmenter.merge_ratio=3"])
    with pytest.raises(ConfigError, match="a key of segmenter@peers.kernel_cpd=barbic_gmm, "):
        precheck_command_line(["+experiment=soccer_seg", "peers.kernel_cpd.covariance_type=full"])
    code, lines = _main(monkeypatch, capsys, "+experiment=soccer_seg", "--multirun",
                        "segmenter.alpha=0.03,0.05")
    assert code == 2 and len(lines) == 1 and "choose segmenter=cnlpca first" in lines[0], lines


def test_walk_opt_is_the_papers_setup_with_the_settings_whose_targets_hold():
    """walk_opt builds on walk_opt_paper (the papers' one-step objective on a gyro-only F) and changes the
    phase optimiser to its 10-step objective."""
    paper, opt = (compose([f"+experiment={e}"]) for e in ("walk_opt_paper", "walk_opt"))
    assert (paper.optimisers.phase.horizon, list(paper.sensorimotor.sensors)) == (1, ["gyro"])
    assert (opt.optimisers.phase.horizon, list(opt.regen.cost.phase.gyro.steps)) == (10, [10, 10, 5])
    assert opt.regen.explore.hold_steps == 1 and opt.regen.explore.latent_hold_steps == 10
    assert "lag" in opt.regen.cost.phase and "lag" not in paper.regen.cost.phase
    assert opt.regen.frames and not paper.regen.frames  # paper 1 Fig 11
    assert opt.data == paper.data and opt.segmenter == paper.segmenter


def test_a_mapping_given_a_key_it_lacks_says_how_to_add_one():
    """regen.speedup.phase is a mapping of optimiser settings, empty by default: a key given without + is
    refused by Hydra; the error says how to add the key (not "no such key" of the mapping itself)."""
    with pytest.raises(ConfigError) as e:
        precheck_command_line(["+experiment=walk_opt_paper", "regen.speedup.phase={horizon:30}"])
    msg = str(e.value)
    assert "regen.speedup.phase" in msg and "a mapping" in msg and "no such key" not in msg
    assert "+regen.speedup.phase.NAME=VALUE" in msg and "++regen.speedup.phase={...}" in msg
    with pytest.raises(ConfigError, match="with the keys horizon, rollout_rate"):
        precheck_command_line(["+experiment=walk_opt", "regen.speedup.phase={tol:0.001}"])
    # the two ways it names work
    for ov in ("+regen.speedup.phase.horizon=30", "++regen.speedup.phase={horizon:30}"):
        assert compose(["+experiment=walk_opt_paper", ov]).regen.speedup.phase.horizon == 30


def test_a_value_of_the_wrong_type_names_the_key():
    """The regen block is a typed schema: a value of the wrong type stops at composition, naming the key."""
    for ov, why in (("regen.explore.runs=abc", "Integer"), ("regen.frames=maybe", "bool")):
        with pytest.raises(ConfigError, match=f"'{ov.split('=')[0]}'.*{why}"):
            precheck_command_line(["+experiment=walk_opt_paper", ov])


def test_negative_rate_stops_before_work():
    with pytest.raises(ConfigError) as e:
        precheck_command_line(["data.rate_hz=-5"])
    assert "data.rate_hz" in str(e.value)


def test_bad_value_in_a_sweep_is_caught_before_launch():
    with pytest.raises(ConfigError) as e:
        precheck_command_line(["--multirun", "segmenter.alpha=0.1,1.5"])
    assert "segmenter.alpha" in str(e.value) and "1.5" in str(e.value)


@pytest.mark.parametrize(
    "override,key",
    [
        ("regen.explore.hold_steps=0", "regen.explore.hold_steps"),
        ("regen.cost.phase.gyro.weights=[1.0,-1.0,1.0]", "regen.cost.phase.gyro.weights"),
        ("optimisers.latent3d.eps_theta=9", "optimisers.latent3d.eps_theta"),
        ("optimisers.phase.horizon=0", "optimisers.phase.horizon"),
        ("+regen.bogus=1", "regen.bogus"),
    ],
)
def test_bad_regen_settings_stop_before_the_run_folder(override, key, tmp_path):
    """regen's own checks run in the precheck too, so a bad value leaves no run folder behind."""
    with pytest.raises(ConfigError, match=key):
        precheck_command_line(["+experiment=walk_opt_paper", override])
    out = tmp_path / "run"
    r = _cli("+experiment=walk_opt_paper", override, f"hydra.run.dir={out}")
    assert r.returncode == 2 and key in r.stderr and not out.exists(), r.stderr


def test_unknown_task():
    with pytest.raises(ConfigError, match="task"):
        precheck_command_line(["task=dance"])


def test_cfg_job_prints_the_groups():
    r = _cli("--cfg", "job")
    assert r.returncode == 0, r.stderr
    for g in GROUPS:
        assert f"\n{MAPPED.get(g, g)}:" in "\n" + r.stdout, g


def test_multirun_flag_may_stand_between_overrides():
    from hoapexp.__main__ import hoist_multirun

    argv = ["+experiment=soccer_seg", "--multirun", "segmenter.alpha=0.1,0.2"]
    assert hoist_multirun(argv) == ["--multirun", "+experiment=soccer_seg", "segmenter.alpha=0.1,0.2"]
    assert hoist_multirun(["a=1"]) == ["a=1"]


def test_help_names_every_preset_and_group_option():
    r = _cli("--help")
    assert r.returncode == 0
    text = r.stdout
    assert text.startswith("hoapexp: motion recognition and regeneration")
    for name in group_options("experiment"):
        assert f"+experiment={name} " in text, name
    from hoapexp.config_check import groups_help

    assert groups_help() in text  # every group's options, from the config tree
    for group in GROUPS:
        line = next((ln for ln in text.splitlines() if ln.strip().startswith(group + " ")), "")
        for option in group_options(group):
            assert option in line, (group, option)


def test_a_config_folder_of_ones_own(tmp_path):
    (tmp_path / "experiment").mkdir()
    (tmp_path / "experiment" / "mine.yaml").write_text(
        "# @package _global_\ndefaults:\n  - soccer_seg\n  - _self_\nsegmenter:\n  merge_ratio: 3.0\n")
    r = _cli("--config-dir", str(tmp_path), "+experiment=mine", "--cfg", "job")
    assert r.returncode == 0, r.stderr
    assert "merge_ratio: 3.0" in r.stdout and "CurveSegmenter" in r.stdout


def test_the_objective_a_run_returns_to_a_sweeper():
    from hoapexp.app import objective_value

    metrics = {"after_merge": {"f1_window": 0.75, "cuts": [3, 9]}, "optimisers": {"phase": {"score": None}}}
    assert objective_value(metrics, None) is None
    assert objective_value(metrics, "after_merge.f1_window") == 0.75
    assert objective_value(metrics, "after_merge.cuts.1") == 9.0
    assert np.isnan(objective_value(metrics, "optimisers.phase.score"))  # a walk that fell: a failed trial
    with pytest.raises(ConfigError, match=r"objective.*no 'f1' there \(keys: cuts, f1_window\)"):
        objective_value(metrics, "after_merge.f1")
    with pytest.raises(ConfigError, match="not list"):
        objective_value(metrics, "after_merge.cuts")
    with pytest.raises(ConfigError, match="objective"):
        check_config(compose(["objective=''"]))


def test_a_glob_sweep_of_a_group_is_checked_before_launch():
    """--multirun +condition=glob(...): every matched option is composed and checked first; a glob that
    matches none is one line naming the group."""
    precheck_command_line(["+experiment=walk_conditions", "--multirun", "+condition=glob(period_*)"])
    with pytest.raises(ConfigError, match="condition.*a glob matching options of"):
        precheck_command_line(["+experiment=walk_conditions", "--multirun", "+condition=glob(nothing*)"])


@pytest.mark.parametrize("override", ["optimiser.eps_theta=0.05", "regen.latent.tube_radius=0.02",
                                      "optimiser=latent3d"])
def test_an_optimiser_setting_outside_optimisers_names_where_they_are(override):
    with pytest.raises(ConfigError) as e:
        precheck_command_line(["+experiment=walk_opt", override])
    assert e.value.key == override.split("=")[0]
    assert "optimisers.latent3d, optimisers.phase" in str(e.value)


def test_a_nested_key_under_no_mapping_names_the_first_wrong_part():
    with pytest.raises(ConfigError) as e:
        precheck_command_line(["+experiment=walk_opt", "optimisers.bogus.x=1"])
    assert e.value.key == "optimisers.bogus" and "latent3d, phase" in str(e.value)

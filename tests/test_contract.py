"""One contract per kind of component, in the spirit of scikit-learn's estimator checks: every option of the
``segmenter``, ``reducer``, ``sensorimotor`` and ``optimiser`` groups, built from its config as a run builds
it, goes through the same checks: every parameter declared, fit (setup) returns self and leaves the
parameters as they were, the outputs tile the recording, a bad value of any parameter stops with an error
naming it, the input is checked."""

from __future__ import annotations

import copy
import functools

import numpy as np
import pytest
from omegaconf import open_dict

from hoapexp.components import instantiate_checked, named_under
from hoapexp.config_check import MAPPED, compose, group_options
from hoapexp.errors import ConfigError, DataError
from hoapexp.params import Component
from hoapexp.reduce.base import Reducer
from hoapexp.segment.base import Segmenter, check_segments
from hoapexp.segment.models import KINDS
from hoapexp.segment.synthetic import closed_curves
from hoapexp.tasks.segment import make_component

RATE = 50.0
RUNTIME = {"rate_hz": RATE, "seed": 0, "progress": False}
SEGMENTERS = group_options("segmenter")
REDUCERS = group_options("reducer")
SENSORIMOTORS = group_options("sensorimotor")
OPTIMISERS = group_options("optimiser")


#: settings shrunk for speed (the contract, not the result, is under test)
SHRUNK = {("reducer", "nlpca"): {"max_iter": 30}}


@functools.cache
def _composed(group: str, option: str):
    return compose([f"{group}={option}", "progress=false"])


def _build(group: str, option: str, **values):
    """The option's component as the segmentation task builds it, with ``values`` set in its config."""
    node = copy.deepcopy(_composed(group, option))[group]
    values = {**SHRUNK.get((group, option), {}), **values}
    with open_dict(node):
        for k, v in values.items():
            node[k] = v
    return make_component(group, node, **RUNTIME)


@pytest.fixture(autouse=True, scope="module")
def _one_thread():
    """One thread, as a run has (``threads: 1``)."""
    from hoapexp.app import limited_threads

    with limited_threads(1):
        yield


def _latent() -> np.ndarray:
    """Three stretches of two closed curves (about 14 s at RATE): something every segmenter can cut."""
    Z, _, _ = closed_curves(order="ABA", cycles=4.0, seed=0)
    return Z


def _joints() -> np.ndarray:
    """(300, 6) points near a curve: something every reducer can reduce."""
    rng = np.random.default_rng(0)
    t = np.linspace(0, 2 * np.pi, 300)
    X = np.stack([np.cos(t), np.sin(t), np.cos(2 * t), np.sin(2 * t), t / 3, np.cos(t) * np.sin(t)], 1)
    return X + rng.normal(0, 0.01, X.shape)


# ---------------------------------------------------------------------------------------------- segmenters
@pytest.fixture(scope="module", params=SEGMENTERS)
def fitted(request):
    """(option, its parameters before fit, what fit returned, the segmenter, Z)."""
    Z = _latent()
    seg = _build("segmenter", request.param)
    before = copy.deepcopy(seg.get_params())
    return request.param, before, seg.fit(Z), seg, Z


@pytest.mark.parametrize("option", SEGMENTERS)
def test_every_parameter_is_declared(option):
    seg = _build("segmenter", option)
    assert isinstance(seg, Segmenter)
    assert set(type(seg).params) == set(type(seg).param_names())
    seg.check_params()


def test_fit_returns_self_and_leaves_the_parameters(fitted):
    option, before, returned, seg, _ = fitted
    assert returned is seg, option
    assert seg.get_params() == before, option


def test_the_outputs_tile_the_recording(fitted):
    option, _, _, seg, Z = fitted
    T = len(Z)
    check_segments(seg.segments_, T)
    assert sorted({s.action for s in seg.segments_}) == list(range(len(seg.actions_))), option
    before = seg.segments_before_merge_
    check_segments(before, T)
    assert [s.action for s in before] == list(range(len(before))), option
    assert seg.kinds_ == [] or (len(seg.kinds_) == len(seg.actions_) and set(seg.kinds_) <= set(KINDS))
    assert seg.nets_before_merge_ == [] or len(seg.nets_before_merge_) == len(before)
    assert seg.estimates_ is None or isinstance(seg.estimates_, dict)
    D = seg.segment_distances()
    n = len(seg.segments_)
    assert D is None or (D.shape == (n, n) and np.allclose(D, D.T))


def _bad_values_are_named(group: str, option: str) -> None:
    """Each value a declared constraint refuses, set in the option's config: an error naming the key."""
    cls = type(_build(group, option))
    for name, rule in cls.params.items():
        for bad in rule.refused():
            with pytest.raises(ConfigError) as e:
                _build(group, option, **{name: bad})
            assert e.value.key == f"{group}.{name}", (name, bad, str(e.value))


@pytest.mark.parametrize("option", SEGMENTERS)
def test_a_bad_value_of_any_parameter_names_it(option):
    _bad_values_are_named("segmenter", option)


@pytest.mark.parametrize("option", SEGMENTERS)
def test_the_input_is_checked(option):
    seg = _build("segmenter", option)
    Z = _latent()
    bad = Z.copy()
    bad[5, 1] = np.inf
    with pytest.raises(DataError, match=r"input: 1 NaN or infinite values \(first at sample 5, dim 1\)"):
        seg.fit(bad)
    with pytest.raises(DataError, match=r"input: expected latent points of shape \(T, "):
        seg.fit(Z[:, 0])
    with pytest.raises(DataError, match="input: too short to segment"):
        seg.fit(Z[: seg.min_samples() - 1])


# ---------------------------------------------------------------------------------------------- reducers
@pytest.mark.parametrize("option", REDUCERS)
def test_every_reducer_keeps_the_contract(option):
    red = _build("reducer", option)
    assert isinstance(red, Reducer)
    assert set(type(red).params) == set(type(red).param_names())
    X = _joints()
    before = copy.deepcopy(red.get_params())
    assert red.fit(X) is red
    assert red.get_params() == before
    Z = red.transform(X)
    assert Z.shape == (len(X), red.n_components) and np.isfinite(Z).all()
    assert red.inverse_transform(Z).shape == X.shape
    bad = X.copy()
    bad[7, 2] = np.nan
    with pytest.raises(DataError, match="NaN"):
        _build("reducer", option).fit(bad)
    with pytest.raises(ConfigError, match="'reducer.n_components'"), named_under("reducer"):
        _build("reducer", option, n_components=7).fit(X)  # as the task fits it


@pytest.mark.parametrize("option", REDUCERS)
def test_a_bad_value_of_any_reducer_parameter_names_it(option):
    _bad_values_are_named("reducer", option)


# ------------------------------------------------------------------------------- sensorimotor and optimisers
def _at(group: str, option: str) -> tuple[str, str]:
    """(where the option is composed, the override choosing it): ``optimisers.<kind>`` for an optimiser."""
    if group in MAPPED:
        at = f"{MAPPED[group]}.{option}"
        return at, f"{group}@{at}"
    return group, group


def _instance(group: str, option: str, **values):
    """The option's object as the walk study builds it (:func:`instantiate_checked`), ``values`` set."""
    at, choice = _at(group, option)
    node = copy.deepcopy(_composed(choice, option)).get(MAPPED[group]).get(option) if group in MAPPED \
        else copy.deepcopy(_composed(group, option))[group]
    with open_dict(node):
        for k, v in {**SHRUNK.get((group, option), {}), **values}.items():
            node[k] = v
    return instantiate_checked(at, node)


SHRUNK[("sensorimotor", "rbf")] = {"n_centres": 8}
_MODELS = [("sensorimotor", o) for o in SENSORIMOTORS] + [("optimiser", o) for o in OPTIMISERS]


@pytest.mark.parametrize("group,option", _MODELS)
def test_every_model_and_optimiser_parameter_is_declared_and_a_bad_value_named(group, option):
    obj = _instance(group, option)
    assert isinstance(obj, Component)
    assert set(type(obj).params) == set(type(obj).param_names())
    at, _ = _at(group, option)
    for name, rule in type(obj).params.items():
        for bad in rule.refused():
            with pytest.raises(ConfigError) as e:
                _instance(group, option, **{name: bad}).check_params()  # a model checks on use
            assert e.value.key == f"{at}.{name}", (name, bad, str(e.value))


def _fitted_model(input: str):
    from hoapexp.regen.model.synthetic import latent_curve, latent_runs, phase_runs

    if input == "theta":
        runs = phase_runs(n_runs=2, T=150, seed=0)
        return _instance("sensorimotor", "rbf", n_centres=8).fit(runs), None
    curve = latent_curve(0)
    runs, _ = latent_runs(curve, n_runs=2, T=150, seed=0)
    return _instance("sensorimotor", "rbf", n_centres=8, input="z").fit(runs), curve


@pytest.mark.parametrize("option", SENSORIMOTORS)
def test_fit_returns_self_and_leaves_the_model_parameters(option):
    from hoapexp.regen.model.synthetic import phase_runs

    model = _instance("sensorimotor", option)
    before = copy.deepcopy(model.get_params())
    assert model.fit(phase_runs(n_runs=2, T=150, seed=0)) is model
    assert model.get_params() == before


@pytest.mark.parametrize("option", OPTIMISERS)
def test_setup_returns_self_and_leaves_the_optimiser_parameters(option):
    from hoapexp.regen.model.synthetic import latent_problem

    opt = _instance("optimiser", option, n_grid=4, dense_grid=20)
    before = copy.deepcopy(opt.get_params())
    if option == "phase":
        model, _ = _fitted_model("theta")
        assert opt.setup(model, rollout_step=0.1) is opt
    else:
        model, curve = _fitted_model("z")
        assert opt.setup(model, curve, *latent_problem(curve), rollout_step=0.1) is opt
    assert opt.get_params() == before

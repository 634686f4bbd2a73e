"""Components built from config groups, checked: a component's keys against its class's signature, its
own ``check_params``, and every ConfigError it raises named under its group (``alpha`` ->
``segmenter.alpha``). Tasks build their components through :func:`instantiate_checked`."""

from __future__ import annotations

import inspect
from contextlib import contextmanager

from omegaconf import DictConfig, OmegaConf

from hoapexp.errors import ConfigError, HoapexpError


def check_component(group: str, node: DictConfig) -> object:
    """Check a component's keys against its class's signature, then construct it and run its checks.

    Constructing is cheap (``__init__`` stores arguments only); a component that validates its arguments
    does so in ``__init__`` or in a ``check_params()`` method, raising ConfigError with its own key name,
    which is prefixed here with the group.
    """
    from hydra.utils import get_object

    target = node.get("_target_")
    if target is None:
        raise ConfigError(f"{group}._target_", None, "the class or function that builds the component")
    try:
        obj = get_object(target)
    except Exception as exc:
        raise ConfigError(f"{group}._target_", target, f"an importable class ({exc})") from None
    sig = inspect.signature(obj)
    params = sig.parameters
    takes_kwargs = any(p.kind is p.VAR_KEYWORD for p in params.values())
    keys = [str(k) for k in node.keys() if not str(k).startswith("_")]
    if not takes_kwargs:
        for k in keys:
            if k not in params:
                raise ConfigError(f"{group}.{k}", node.get(k),
                                  f"no such parameter of {obj.__name__}; allowed: " + ", ".join(params))
    missing = [n for n, p in params.items() if p.default is p.empty and p.kind in (p.POSITIONAL_OR_KEYWORD,
               p.KEYWORD_ONLY) and n not in keys]
    partial = bool(node.get("_partial_", False))
    if missing and not partial:
        raise ConfigError(f"{group}.{missing[0]}", None, f"a value is required by {obj.__name__}")
    for k in keys:
        if OmegaConf.is_missing(node, k):
            raise ConfigError(f"{group}.{k}", "???", "a value is required (set it on the command line)")
    return instantiate_checked(group, node)


def _prefixed(group: str, exc: ConfigError) -> ConfigError:
    """The component's key under its group (``alpha`` -> ``segmenter.alpha``), once."""
    key = exc.key if exc.key.startswith(f"{group}.") else f"{group}.{exc.key}"
    return ConfigError(key, exc.value, exc.allowed)


@contextmanager
def named_under(group: str):
    """A ConfigError raised inside (a component's ``fit`` finding a value wrong for the data) with its key
    under the group (``n_components`` -> ``reducer.n_components``)."""
    try:
        yield
    except ConfigError as exc:
        raise _prefixed(group, exc) from None


def instantiate_checked(group: str, node: DictConfig, **kwargs) -> object:
    """``hydra.utils.instantiate`` with the component's ConfigError keys prefixed by the group."""
    from hydra.errors import InstantiationException
    from hydra.utils import instantiate

    try:
        with named_under(group):
            obj = instantiate(node, **kwargs)
            check = getattr(obj, "check_params", None)
            if callable(check):
                check()
            return obj
    except InstantiationException as exc:
        cause = exc.__cause__
        if isinstance(cause, ConfigError):
            raise _prefixed(group, cause) from None
        if isinstance(cause, HoapexpError):
            raise cause from None
        raise

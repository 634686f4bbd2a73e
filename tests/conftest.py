"""Shared test fixtures: paths to ../shared (CI has it beside the clone) and a composed, shrunk config."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib
import pytest

matplotlib.use("Agg")

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip(f"{SHARED} is not there (CI puts ../shared beside the clone)")
    return SHARED


@pytest.fixture(autouse=True, scope="session")
def _private_cache(tmp_path_factory):
    """Simulated sessions are cached in a folder of this test session unless CI sets one."""
    if "HOAPEXP_CACHE" not in os.environ:
        os.environ["HOAPEXP_CACHE"] = str(tmp_path_factory.mktemp("hoapexp-cache"))
    yield


@pytest.fixture(scope="session")
def need_extra():
    """``need_extra(module)``: skip the test, naming the extra of pyproject.toml, unless ``module`` (a Hydra
    plugin of the ``cluster`` extra) is installed."""
    def need(module: str, extra: str = "cluster"):
        return pytest.importorskip(module, reason=f"needs the [{extra}] extra ({module} is not installed): "
                                   f"pip install -e \".[dev,{extra}]\"")

    return need


@pytest.fixture(scope="session")
def script():
    """A script of the checkout loaded as a module: ``script("benchmarks/bench_recognition.py")``."""
    import importlib.util

    def load(rel: str):
        path = REPO / rel
        spec = importlib.util.spec_from_file_location(path.stem, path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        return mod

    return load

"""Where the package's own files live: its Hydra configs (``hoapexp/conf``) and its robots
(``hoapexp/robots``), shipped inside the package so that any install (editable, ``pip install .``, a wheel)
finds them."""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
CONF_DIR = PACKAGE_DIR / "conf"
ROBOTS_DIR = PACKAGE_DIR / "robots"
#: the checkout the package sits in (benchmarks/, experiments/, tests/), when it is run from one
PROJECT_ROOT = PACKAGE_DIR.parent


def check_install() -> None:
    """Raise :class:`~hoapexp.errors.InstallError`, in one line, when the configs or robots are missing."""
    from hoapexp.errors import InstallError

    for what, probe in (("configs", CONF_DIR / "config.yaml"), ("robot files", ROBOTS_DIR / "hoap2")):
        if not probe.exists():
            raise InstallError(f"hoapexp's {what} are missing ({probe} not found): the install is "
                               "broken; reinstall it (pip install --force-reinstall hoapexp, or pip install "
                               "-e . in a checkout)")

"""Where the project's own files live: its Hydra configs (``conf/``) and its robots (``robots/``).

In a checkout both sit at the repository's top level, beside the package; the build carries them into the
wheel as ``hoapexp/conf`` and ``hoapexp/robots`` (``pyproject.toml``: ``package-dir``). The package looks
inside itself first (a wheel install), then beside itself (a checkout, an editable install).
"""

from __future__ import annotations

from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
#: the checkout the package sits in (benchmarks/, experiments/, tests/), when it is run from one
PROJECT_ROOT = PACKAGE_DIR.parent


def data_dir(name: str) -> Path:
    """``hoapexp/<name>`` where a wheel put it, else ``<checkout>/<name>``."""
    inside = PACKAGE_DIR / name
    return inside if inside.is_dir() else PROJECT_ROOT / name


CONF_DIR = data_dir("conf")
ROBOTS_DIR = data_dir("robots")


def check_install() -> None:
    """Raise :class:`~hoapexp.errors.InstallError`, in one line, when the configs or robots are missing."""
    from hoapexp.errors import InstallError

    for what, probe in (("configs", CONF_DIR / "config.yaml"), ("robot files", ROBOTS_DIR / "hoap2")):
        if not probe.exists():
            raise InstallError(f"hoapexp's {what} are missing ({probe} not found): the install is "
                               "broken; reinstall it (pip install --force-reinstall hoapexp, or pip install "
                               "-e . in a checkout)")

"""``python -m hoapexp [overrides]``: the Hydra entry point, a thin shell around :func:`hoapexp.app.run`.

Before Hydra starts, the command line is composed once (every value of a ``--multirun`` sweep too) and each
component's parameters are checked, so a bad value stops with one clear line before any work starts.
"""

from __future__ import annotations

import logging
import sys
import warnings
from pathlib import Path

import hydra
from omegaconf import DictConfig

from hoapexp.app import objective_value, run
from hoapexp.config_check import precheck_command_line, register_help
from hoapexp.errors import HoapexpError
from hoapexp.paths import CONF_DIR, check_install
from hoapexp.regen.study.settings import register

register()  # the typed schema of the regen block, before Hydra composes
register_help()  # the help's list of config groups


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def _hydra_main(cfg: DictConfig) -> float | None:
    """One run; returns its ``objective`` (for a sweeper). In a sweep a job that fails writes its error line
    to ``error.txt`` in its folder (the traceback to its log) and the other jobs go on."""
    from hydra.core.hydra_config import HydraConfig

    hc = HydraConfig.get()
    try:
        metrics = run(cfg, out_dir=hc.runtime.output_dir)
        return objective_value(metrics, cfg.get("objective"))
    except Exception as exc:
        user = isinstance(exc, HoapexpError)
        line = str(exc).strip().splitlines()[0] if user and str(exc).strip() else \
            f"{type(exc).__name__}: {(str(exc).strip().splitlines() or [''])[0]}"
        print(f"error: {line}", file=sys.stderr)
        if hc.mode.name == "RUN":
            if user:
                sys.exit(2)
            raise
        logging.getLogger("hoapexp").error("job failed: %s", line, exc_info=not user)
        out = Path(hc.runtime.output_dir)
        out.mkdir(parents=True, exist_ok=True)
        (out / "error.txt").write_text(line + "\n")
        return float("nan") if cfg.get("objective") else None


def hoist_multirun(argv: list[str]) -> list[str]:
    """``--multirun`` (or ``-m``) moved to the front of the arguments.

    Hydra's argparse takes the overrides as one positional list, so ``A --multirun B`` fails with
    "unrecognized arguments: B"; here the flag may stand anywhere.
    """
    flags = [a for a in argv if a in ("--multirun", "-m")]
    return flags[:1] + [a for a in argv if a not in ("--multirun", "-m")] if flags else list(argv)


def _one_line_warning(message, category, filename, lineno, line=None) -> str:
    """A warning as ``warning: <text>``, without the source line that raised it."""
    return f"warning: {message}\n"


def main() -> None:
    warnings.formatwarning = _one_line_warning
    if sys.argv[1:2] == ["cache"]:  # hoapexp cache list|clear [DIR]: the stage cache, no Hydra
        from hoapexp.cache import cache_command

        sys.exit(cache_command(sys.argv[2:]))
    sys.argv[1:] = hoist_multirun(sys.argv[1:])
    try:
        check_install()
        precheck_command_line(sys.argv[1:])
    except HoapexpError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(2)
    _hydra_main()


if __name__ == "__main__":
    main()

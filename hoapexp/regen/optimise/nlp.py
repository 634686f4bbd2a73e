"""CasADi solver settings shared by the phase and latent optimisers: quiet, warm-startable, optionally JIT."""

from __future__ import annotations

import contextlib
import os
import sys

import casadi
import numpy as np

from hoapexp.errors import ConfigError
from hoapexp.regen.model.products import blas_plugin, openblas_lib

SOLVERS = ("sqpmethod", "ipopt", "grid")
QPSOLS = ("qrqp", "qpoases")
_QP_OPTIONS = {
    "qrqp": {"print_iter": False, "print_header": False, "print_info": False, "error_on_fail": False},
    "qpoases": {"printLevel": "none", "error_on_fail": False},
}


_JIT_DIR: list[str] = []


def _jit_dir() -> str:
    """This process's folder for compiled code, removed when the process exits (each process made one in
    the temporary folder and left it behind, empty, since CasADi deletes its own files)."""
    if not _JIT_DIR:
        import atexit
        import shutil
        import tempfile

        d = tempfile.mkdtemp(prefix="hoapexp_jit_")
        atexit.register(shutil.rmtree, d, True)
        _JIT_DIR.append(d + os.sep)
    return _JIT_DIR[0]




def jit_options(compile: bool) -> dict:
    """Options that compile a CasADi function with the system C compiler (gcc), or nothing. Build the
    function inside :func:`compiling`. The code links CasADi's OpenBLAS when :func:`blas_plugin` uses it
    (generated BLAS products call dgemm_)."""
    if not compile:
        return {}
    jit = {"flags": ["-O2"], "verbose": False, "directory": _jit_dir()}
    lib = openblas_lib() if blas_plugin() else None
    if lib:
        jit["linker_flags"] = [f"-L{os.path.dirname(lib)}", f"-l:{os.path.basename(lib)}",
                               f"-Wl,-rpath,{os.path.dirname(lib)}"]
    return {"jit": True, "compiler": "shell", "jit_temp_suffix": True, "jit_options": jit}


@contextlib.contextmanager
def compiling(compile: bool):
    """Build compiled CasADi functions here: CasADi writes its generated C files into the working
    directory (and leaves them there when the process is killed mid-compile), so for the duration the
    working directory is one temporary folder per process."""
    if not compile:
        yield
        return
    cwd = os.getcwd()
    os.chdir(_jit_dir())
    try:
        yield
    finally:
        os.chdir(cwd)


def _solver_options(solver: str, compile: bool, max_iter: int, tol: float, hessian: str, qpsol: str,
                    jac_fg) -> dict:
    """nlpsol's options for :func:`nlp_solver`."""
    # calc_lam_p: nlpsol's base class otherwise differentiates the Lagrangian with respect to every
    # parameter after each solve (the multipliers of p, which nothing here reads): a third of a phase step's
    # solve time, for the same answers
    opts: dict = {"print_time": False, "error_on_fail": False, "calc_lam_p": False}
    opts.update(jit_options(compile))
    if solver == "sqpmethod":
        opts.update(
            {
                "qpsol": qpsol,
                "hessian_approximation": "limited-memory" if hessian == "limited-memory" else "exact",
                "print_header": False,
                "print_iteration": False,
                "print_status": False,
                "max_iter": max_iter,
                "tol_pr": tol,
                "tol_du": tol,
                "qpsol_options": _QP_OPTIONS[qpsol],
            }
        )
        if hessian == "exact":
            opts["convexify_strategy"] = "eigen-clip"
        if jac_fg is not None:
            opts["jac_fg"] = jac_fg
    elif solver == "ipopt":
        opts.update(
            {
                "ipopt.print_level": 0,
                "ipopt.sb": "yes",
                "ipopt.max_iter": max_iter,
                "ipopt.tol": tol,
                "ipopt.constr_viol_tol": max(tol, 1e-10),  # IPOPT's default 1e-4 would pass broken limits
                # the seed is the grid's best point: keep IPOPT near it instead of pushing it inside the box
                "ipopt.warm_start_init_point": "yes",
                "ipopt.warm_start_bound_push": 1e-9,
                "ipopt.warm_start_mult_bound_push": 1e-9,
                "ipopt.mu_init": 1e-4,
                "ipopt.hessian_approximation": "exact",
            }
        )
    else:
        raise ConfigError("solver", solver, "sqpmethod or ipopt for an NLP")
    return opts


def nlp_solver(
    name: str,
    nlp: dict,
    solver: str,
    compile: bool,
    max_iter: int,
    tol: float,
    hessian: str = "limited-memory",
    qpsol: str = "qrqp",
    jac_fg: casadi.Function | None = None,
) -> casadi.Function:
    """A quiet nlpsol: sqpmethod (qrqp QP; ``hessian`` "limited-memory" BFGS or "exact" made convex by
    eigenvalue clipping, since the objectives are not convex) or IPOPT (exact Hessian). ``jac_fg``
    (sqpmethod only): the Function of the objective's gradient and the constraints' Jacobian that
    sqpmethod would otherwise derive itself (see :func:`forward_jac_fg`).

    CasADi 3.8's qrqp corrupted the heap (glibc ``free(): invalid next size``) on NLPs without any
    constraint row; callers give sqpmethod at least one constraint.
    """
    opts = _solver_options(solver, compile, max_iter, tol, hessian, qpsol, jac_fg)
    quiet = _c_stdout_silenced() if solver == "sqpmethod" and qpsol == "qpoases" else contextlib.nullcontext()
    # qpOASES prints its licence banner from C at every construction; printLevel does not stop it
    with quiet, compiling(compile):
        return casadi.nlpsol(name, solver, nlp, opts)


def forward_jac_fg(x, p, f, g, compile: bool, df=None) -> casadi.Function:
    """sqpmethod's ``jac_fg`` (x, p) -> (f, df/dx, g, dg/dx) for a scalar decision x, with df/dx given
    (``df``) or by one forward directional derivative. CasADi derives the objective's gradient in reverse
    mode, which for one variable costs more than the forward sweep: about 1.5x on the phase optimiser's
    rollout objective (dense MX products). The same numbers to rounding."""
    if x.numel() != 1:
        raise ValueError("forward_jac_fg is for one decision variable")
    if df is None:
        df = casadi.jtimes(f, x, type(x)(1), False)
    with compiling(compile):
        return casadi.Function("jac_fg", [x, p], [f, df, g, casadi.jacobian(g, x)],
                               ["x", "p"], ["f", "jac_f_x", "g", "jac_g_x"], jit_options(compile))


@contextlib.contextmanager
def _c_stdout_silenced():
    """Send file descriptor 1 (C-level stdout) to /dev/null for the duration; Python's buffer is flushed."""
    sys.stdout.flush()
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):  # a replaced stdout without a descriptor: nothing to do
        yield
        return
    saved = os.dup(fd)
    try:
        with open(os.devnull, "w") as null:
            os.dup2(null.fileno(), fd)
            yield
    finally:
        os.dup2(saved, fd)
        os.close(saved)


def parabola(s: np.ndarray, f: np.ndarray, k: int) -> tuple[float, float] | None:
    """The parabola through grid points k-1, k, k+1 of f(s): (its vertex, kept within s[k-1]..s[k+1], and
    its curvature f''), or None where k is an end of the grid, a value is not finite or the parabola is
    not convex. Refines a grid's best point before an NLP starts there."""
    if not 0 < k < len(s) - 1 or not np.isfinite(f[k - 1 : k + 2]).all():
        return None
    (a, b, c), (fa, fb, fc) = s[k - 1 : k + 2], f[k - 1 : k + 2]
    curv = 2.0 * ((fc - fb) / (c - b) - (fb - fa) / (b - a)) / (c - a)  # twice the second divided difference
    if not curv > 0.0:
        return None
    slope = (fc - fb) / (c - b) - 0.5 * curv * (c - b)  # f'(b) of the parabola
    return float(np.clip(b - slope / curv, a, c)), float(curv)


class BufferedCall:
    """Evaluate a CasADi Function on bound numpy arrays (``Function.buffer``): no argument conversion per
    call. Converting a numpy array to a DM costs about 30 us here, several times a whole small Function
    call, so a per-step solve spends less time in Python. ``call(*args)`` copies each argument into its
    input array (a scalar fills it) and returns the output arrays themselves, overwritten by the next call;
    a nonzero return code raises RuntimeError (as an ordinary call would), and ``stats()`` is the
    Function's stats of that evaluation."""

    def __init__(self, fn: casadi.Function):
        self.fn = fn
        with _c_stdout_silenced():  # a buffer has its own memory: a qpOASES solver prints its banner again
            self._buf, self._eval = fn.buffer()
        self.args = [np.zeros(fn.nnz_in(i)) for i in range(fn.n_in())]
        self.res = [np.zeros(fn.nnz_out(i)) for i in range(fn.n_out())]
        for i, a in enumerate(self.args):
            self._buf.set_arg(i, memoryview(a))
        for i, a in enumerate(self.res):
            self._buf.set_res(i, memoryview(a))

    def call(self, *args) -> list[np.ndarray]:
        for a, v in zip(self.args, args, strict=False):
            a[:] = v
        self._eval()
        if self._buf.ret() != 0:
            raise RuntimeError(f"{self.fn.name()} returned code {self._buf.ret()}")
        return self.res

    def stats(self) -> dict:
        return self._buf.stats()

"""Compiled kernels (docs/theory/compiled_kernels.md).

The few functions a time step calls many times (the manoeuvring model's equations and its RK4 step, the stacked
seakeeping step), and the 2D section solver's loops over panel nodes (hydro.section.kernels), are written once, in
plain Python on floats, tuples and numpy arrays, and decorated with `kernel`: with numba installed it compiles them
to machine code (numba.njit, cached on disk next to the source), without it (or with the environment variable
HYDRO_JIT=0) they run as written. The source is the same either way, so the interpreted function (`f.py_func` of a
compiled one) is the reference the compiled one is tested against (tests/test_compiled.py,
tests/test_section_kernels.py).
"""

from __future__ import annotations

import os
import warnings

__all__ = ["kernel", "COMPILED", "interpreted"]


def _numba():
    if os.environ.get("HYDRO_JIT", "1").strip() == "0":
        return None
    try:
        import numba
    except ImportError:
        return None
    return numba


_NUMBA = _numba()
#: whether the kernels are compiled (numba present and HYDRO_JIT is not 0)
COMPILED = _NUMBA is not None


def kernel(fn=None, *, inline: bool = False):
    """fn compiled by numba (nopython, no GIL held, cached on disk), or fn itself without numba.

    ``@kernel(inline=True)``: a small helper that other kernels call per element, compiled into each caller
    (numba's inline='always') instead of being called through its own entry point."""
    if fn is None:
        return lambda f: kernel(f, inline=inline)
    if _NUMBA is None:
        return fn
    options = dict(cache=True, nogil=True)
    if inline:
        options["inline"] = "always"
    with warnings.catch_warnings():   # a read-only source folder (an FMU's resources): compiled without the cache
        warnings.simplefilter("ignore", _NUMBA.NumbaWarning)
        return _NUMBA.njit(**options)(fn)


def interpreted(fn):
    """The plain-Python function behind a kernel (itself without numba)."""
    return getattr(fn, "py_func", fn)

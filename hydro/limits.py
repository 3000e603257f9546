"""Resource budgets: the largest problems the library accepts, checked before any expensive work.

Every entry point that allocates arrays or loops in proportion to a user-chosen size asks this module first; a
request beyond a budget raises BudgetError (a ValueError) naming the sizes, the option that sets them and the bound,
so that a mistyped `--lid 1000000` is an immediate, clear error instead of a memory error or an hour of CPU.

The bounds are generous for the method (docs/robustness.md lists them with the costs they stand for): a section
needs tens to a few hundred panels, a table a few thousand wave points, a memory fit orders below 20.
"""

from __future__ import annotations

import math
import numbers

__all__ = ["BudgetError", "MAX_PANELS", "MAX_LID_POINTS", "MAX_CONTOUR_POINTS", "MAX_LIST_VALUES",
           "MAX_WAVE_POINTS", "MAX_TABLE_BYTES", "MAX_TABLE_FILE_BYTES", "MAX_MEMORY_ORDER", "MAX_SIM_STEPS", "MAX_ADVANCE_STEPS",
           "MAX_GRID_POINTS", "MAX_SECTION_WORK", "check_count", "check_panels", "check_section_work", "check_lid", "check_contour_points", "check_list_size",
           "check_wave_points", "table_bytes", "check_table_build", "check_memory_order", "check_run_length",
           "check_advance_steps"]

#: panels on one section contour (the dense BEM system is (n + lid) x n complex; the work grows like n^2 to n^3:
#: 1000 panels take ~2 s to set up and ~5 s per frequency on one core, bench/fuzz_report.py)
MAX_PANELS = 1000
#: interior free-surface (lid) points of the irregular-frequency removal (extra rows of the same system)
MAX_LID_POINTS = 1000
#: work of one `hydro section` table: frequencies x panels^2 (1000 panels at 120 frequencies ~ 10 min on one core)
MAX_SECTION_WORK = 120 * 1000**2
#: points of one contour (the self-intersection and thin-part checks work on a spatial grid: ~0.3 s for 10 000)
MAX_CONTOUR_POINTS = 20_000
#: values in one list option (--kr, --wavelength-ratio, --heading, --nu-l, --drift, --fn)
MAX_LIST_VALUES = 5000
#: wave points (frequency x heading [x drift]) of one strip-theory run: each needs its own diffraction solution
#: on every station (~7 ms per point for the S-175: 10 000 points ~ 70 s)
MAX_WAVE_POINTS = 10_000
#: section-grid frequencies of a table's radiation grid (omega_grid)
MAX_GRID_POINTS = 2000
#: bytes of the arrays of one table (build) and of all members of a table file (load)
MAX_TABLE_BYTES = 2 * 1024**3
#: bytes of a table file on disk (it is read whole, once, to be hashed and parsed)
MAX_TABLE_FILE_BYTES = 2 * 1024**3
#: order of one coupling of the state-space memory fit (relaxed vector fitting; the fits stop far below this)
MAX_MEMORY_ORDER = 60
#: time steps of one command-line simulation (the output has one row per step: ~200 bytes of CSV each)
MAX_SIM_STEPS = 5_000_000
#: time steps of one advance_to call of the simulation API (ShipSimulation, SteeredShipSimulation, the model): at
#: ~30 us per step ~2.5 min of computing; a target time of 1e300 s is refused at once instead of looping forever
MAX_ADVANCE_STEPS = 5_000_000


class BudgetError(ValueError):
    """A requested size beyond a resource budget of hydro.limits; the message names the option and the bound."""


def _label(name: str, option: str | None) -> str:
    return f"{name} ({option})" if option and option != name else name


def check_count(name: str, value, lo: int, hi: int, option: str | None = None) -> int:
    """value as an int if it is an integer (not a bool) in [lo, hi]; else BudgetError naming it."""
    label = _label(name, option)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        if isinstance(value, float) and math.isfinite(value) and value == int(value):
            value = int(value)
        else:
            raise BudgetError(f"{label} must be an integer, got {value!r}")
    v = int(value)
    if v < lo:
        raise BudgetError(f"{label} = {v} must be at least {lo}")
    if v > hi:
        raise BudgetError(f"{label} = {v} exceeds the limit of {hi} (hydro.limits)")
    return v


def check_panels(n_panels, option: str | None = "--panels") -> int:
    return check_count("number of panels", n_panels, 4, MAX_PANELS, option)


def check_lid(n_lid, option: str | None = "--lid") -> int:
    return check_count("number of lid points", n_lid, 0, MAX_LID_POINTS, option)


def check_section_work(n_panels: int, n_frequencies: int) -> int:
    """Refuse a section table of n_frequencies solves with n_panels panels beyond MAX_SECTION_WORK."""
    work = int(n_frequencies) * int(n_panels) ** 2
    if work > MAX_SECTION_WORK:
        raise BudgetError(f"{n_frequencies} frequencies (--kr) with {n_panels} panels (--panels) exceed the work limit "
                          f"of frequencies x panels^2 <= {MAX_SECTION_WORK:.3g} (hydro.limits; e.g. "
                          f"{MAX_SECTION_WORK // max(int(n_panels), 1) ** 2} frequencies at {n_panels} panels)")
    return work


def check_contour_points(n_points: int, what: str = "contour") -> int:
    if n_points > MAX_CONTOUR_POINTS:
        raise BudgetError(f"{what} has {n_points} points, more than the limit of {MAX_CONTOUR_POINTS} (hydro.limits)")
    return n_points


def check_list_size(n_values: int, option: str) -> int:
    if n_values > MAX_LIST_VALUES:
        raise BudgetError(f"{option}: {n_values} values, more than the limit of {MAX_LIST_VALUES} per list "
                          "(hydro.limits)")
    return n_values


def check_wave_points(sizes: dict) -> int:
    """sizes: option -> number of values (e.g. {'--heading': 2, '--wavelength-ratio': 90001}); their product is
    the number of wave points of one strip-theory run."""
    n = math.prod(int(v) for v in sizes.values())
    if n > MAX_WAVE_POINTS:
        parts = " x ".join(f"{v} ({k})" for k, v in sizes.items())
        raise BudgetError(f"{parts} = {n} wave points, more than the limit of {MAX_WAVE_POINTS} per run "
                          "(hydro.limits)")
    return n


def table_bytes(n_fn: int, n_chi: int, n_omega: int, n_beta: int, n_grid: int) -> int:
    """Bytes of the arrays of one table (the layout of hydro.tables.table): real 5x5 blocks A1, B1, A_tau, B_tau,
    B_visc and omega_e0 per (fn, chi, omega); complex 5-vectors F1, F1_fk, F_tau, xi1, xi_tau; xi per (fn, beta, chi,
    omega); A_grid, B_grid, Z_current_grid per (fn, grid), the coordinates."""
    pts = n_fn * n_chi * n_omega
    return int(8 * (pts * (5 * 25 + 1) + n_fn * n_grid * 25 * 2 + n_fn * 25)
               + 16 * (pts * 5 * 5 + n_fn * n_beta * n_chi * n_omega * 5 + n_fn * n_grid * 25)
               + 8 * (2 * n_omega + n_chi + 2 * n_fn + n_beta + n_grid + 50))


def check_table_build(n_fn: int, n_chi: int, n_omega: int, n_beta: int, n_grid: int) -> int:
    """Refuse a table whose arrays or wave points exceed the budgets (before any section is solved)."""
    n_fn, n_chi, n_omega, n_beta = (check_count(nm, v, 1, MAX_LIST_VALUES, opt) for nm, v, opt in
                                    (("Froude numbers", n_fn, "--fn"), ("headings", n_chi, "--heading"),
                                     ("frequencies", n_omega, "--wavelength-ratio"),
                                     ("drift angles", n_beta, "--drift")))
    check_count("section-grid frequencies", n_grid, 8, MAX_GRID_POINTS, "omega_grid_n")
    check_wave_points({"--fn": n_fn, "--heading": n_chi, "--wavelength-ratio": n_omega})
    nbytes = table_bytes(n_fn, n_chi, n_omega, n_beta, n_grid)
    if nbytes > MAX_TABLE_BYTES:
        raise BudgetError(f"a table of {n_fn} Froude numbers (--fn) x {n_chi} headings (--heading) x {n_omega} "
                          f"frequencies (--wavelength-ratio) x {n_beta} drift angles (--drift) needs "
                          f"{nbytes / 1024**3:.1f} GiB of arrays, more than the limit of "
                          f"{MAX_TABLE_BYTES / 1024**3:.0f} GiB (hydro.limits)")
    return nbytes


def check_memory_order(max_order, option: str | None = "--max-order") -> int:
    return check_count("largest memory order", max_order, 1, MAX_MEMORY_ORDER, option)


def check_run_length(duration: float, dt: float) -> int:
    """Number of steps of a run of `duration` seconds at time step `dt` (both positive finite numbers)."""
    for name, v in (("duration (--duration)", duration), ("time step (--dt)", dt)):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) or v <= 0:
            raise BudgetError(f"{name} must be a positive finite number of seconds, got {v!r}")
    n = int(round(duration / dt))
    if n < 1:
        raise BudgetError(f"a run of {duration:g} s (--duration) is shorter than one time step of {dt:g} s (--dt)")
    if n > MAX_SIM_STEPS:
        raise BudgetError(f"a run of {duration:g} s (--duration) at dt = {dt:g} s (--dt) has {n} steps, more than "
                          f"the limit of {MAX_SIM_STEPS} (hydro.limits)")
    return n


def check_advance_steps(t_from: float, t_end: float, dt: float, name: str = "target time") -> int:
    """Number of steps of dt from t_from to the target time t_end (finite numbers, t_end >= t_from); BudgetError
    naming the target time (or `name`, e.g. a run's duration) if it is beyond MAX_ADVANCE_STEPS."""
    n = (t_end - t_from) / dt - 1e-9     # a float: 1e300 / 1e-3 overflows to inf, not an error
    if not n <= MAX_ADVANCE_STEPS:
        span = t_end if name == "target time" else t_end - t_from
        raise BudgetError(f"{name} {span:g} s is {n:.3g} time steps of dt = {dt:g} s from the model time {t_from:g} s, "
                          f"more than the limit of {MAX_ADVANCE_STEPS} per advance_to call "
                          f"(hydro.limits): advance in shorter intervals")
    return max(math.ceil(n), 0)

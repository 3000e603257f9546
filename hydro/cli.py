"""Command-line interface: ``hydro <command> ...`` (see README.md for the contract of each command)."""

from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np

from hydro.section.geometry import GeometryError
from hydro.io_utils import atomic_savefig, atomic_write_csv, write_csv

from hydro.section.report import BASE_COLUMNS as SECTION_COLUMNS
from hydro.section.report import drift_columns, section_table


class CliError(Exception):
    """A user error: printed as 'hydro: error: ...' with exit status 2."""


def parse_float_list(text: str, name: str) -> np.ndarray:
    """'0.1,0.5,1' or 'start:stop:step' (stop included when it falls on the grid)."""
    text = text.strip()
    try:
        if ":" in text:
            parts = [float(p) for p in text.split(":")]
            if len(parts) != 3:
                raise ValueError
            start, stop, step = parts
            if not all(math.isfinite(v) for v in parts) or step <= 0 or stop < start:
                raise CliError(f"{name}: range {text!r} needs finite start <= stop and step > 0")
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n > 100000:
                raise CliError(f"{name}: range {text!r} has too many values ({n})")
            vals = start + step * np.arange(n)
        else:
            vals = np.array([float(p) for p in text.split(",") if p.strip() != ""])
    except ValueError:
        raise CliError(f"{name}: cannot parse {text!r} (expected 'a,b,c' or 'start:stop:step')") from None
    if vals.size == 0:
        raise CliError(f"{name}: no values given")
    if not np.all(np.isfinite(vals)):
        raise CliError(f"{name}: values must be finite numbers, got {text!r}")
    return vals


def _positive(name):
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not (math.isfinite(v) and v > 0):
            raise argparse.ArgumentTypeError(f"{name} must be a positive finite number, got {text!r}")
        return v
    return conv


def _build_contour(args):
    from hydro.section import geometry

    if args.contour:
        return geometry.read_contour_csv(args.contour)
    shape = args.shape or "semicircle"
    if shape == "semicircle":
        return geometry.semicircle(args.radius if args.radius is not None else 1.0)
    if shape == "rectangle":
        if args.beam is None or args.draft is None:
            raise CliError("--shape rectangle needs --beam and --draft")
        return geometry.rectangle(args.beam, args.draft)
    if shape == "lewis":
        if args.beam is None or args.draft is None or args.area_coefficient is None:
            raise CliError("--shape lewis needs --beam, --draft and --area-coefficient")
        return geometry.lewis_form(args.beam, args.draft, args.area_coefficient)
    raise CliError(f"unknown shape {shape!r}")


def write_csv_file(rows, columns, path):
    """Write atomically: a failure never leaves a partial file behind."""
    atomic_write_csv(path, columns, rows)


def plot_section(rows, path, title, reference=None):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axs = plt.subplots(2, 2, figsize=(9, 7), constrained_layout=True)
    spec = [("a_sway", 2, r"$A_{22}/\rho(2b)^2$ (sway)"), ("b_sway", 3, r"$B_{22}/\rho\omega(2b)^2$ (sway)"),
            ("a_heave", 4, r"$A_{33}/\rho(2b)^2$ (heave)"), ("b_heave", 5, r"$B_{33}/\rho\omega(2b)^2$ (heave)")]
    for ax, (name, col, label) in zip(axs.ravel(), spec):
        ax.plot(rows[:, 1], rows[:, col], "-", lw=1.5, label="BEM (this solver)")
        if reference is not None and name in reference:
            ax.plot(reference["omega_nd"], reference[name], "o", ms=3.5, mfc="none", label="Ursell multipoles")
        ax.set_xlabel(r"$\omega' = \omega\sqrt{b/g}$")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(title)
    atomic_savefig(fig, path)


def cmd_section(args, out=None):
    out = out or sys.stdout
    kr = parse_float_list(args.kr, "--kr")
    if np.any(kr <= 0):
        raise CliError(f"--kr: values must be > 0 (K b = omega^2 b / g), got {kr[kr <= 0][0]:g}")
    if args.tau0 is not None and not math.isfinite(args.tau0):
        raise CliError(f"--tau0 must be a finite number, got {args.tau0}")
    if args.tau0 is not None and abs(args.tau0) > 0.25:
        raise CliError(f"--tau0 {args.tau0:g} is outside |tau0| <= 0.25, where a first-order drift expansion has no "
                       "meaning (the Doppler-shifted waves of K/(1 +- 2 tau) stop radiating at |tau| = 1/4)")
    if not math.isfinite(args.nu0):
        raise CliError(f"--nu0 must be a finite number, got {args.nu0}")
    contour = _build_contour(args)
    rows = section_table(contour, kr, n_panels=args.panels, roll_centre_z=args.roll_centre_z, n_lid=args.lid,
                         tau0=args.tau0, nu0=args.nu0)
    columns = SECTION_COLUMNS + (drift_columns() if args.tau0 is not None else [])
    if args.csv or not args.plot:
        if args.csv:
            write_csv(rows, columns, out)
        else:
            out.write(" ".join(f"{c:>12s}" for c in SECTION_COLUMNS) + "\n")
            for r in rows:
                out.write(" ".join(f"{v:12.6f}" for v in r[: len(SECTION_COLUMNS)]) + "\n")
    if args.plot:
        ref = None
        if contour.name.startswith("semicircle"):
            ref = _ursell_reference(kr)
        plot_section(rows, args.plot, contour.name, ref)
    return 0


def _ursell_reference(kr):
    try:
        from hydro.verification import ursell
    except ImportError:  # pragma: no cover
        return None
    kr = np.asarray(kr, float)
    a33, b33 = ursell.semicircle_heave(kr)
    a22, b22 = ursell.semicircle_sway(kr)
    # oracle normalisation a/(rho R^2), b/(rho omega R^2) -> Fig. 2 normalisation /(2R)^2
    return {"omega_nd": np.sqrt(kr), "a_heave": a33 / 4, "b_heave": b33 / 4, "a_sway": a22 / 4, "b_sway": b22 / 4}


def cmd_demo(args, out=None):
    """The main job (grows with the project): the semicircle verification table and plot against Ursell's
    solution, the paper's Figs. 2-3 (semicircle with lateral drift), the S-175 RAOs at Fn = 0.15 in head and
    beam waves (CSV and plot), the S-175 drift table (.npz), the paper's Figs. 6-15, a 10-minute irregular
    beam-sea simulation of the S-175 drifting at beta0 = -5 deg (time-domain model, CSV and plot), the same run
    through the FMU in fmpy (CSV and plot) and through the ROS 2 node faster than real time (MCAP log), and the log
    read back and replayed."""
    from hydro.section.geometry import semicircle

    out = out or sys.stdout
    os.makedirs(args.out, exist_ok=True)
    kr = np.round(np.arange(0.05, 5.0001, 0.05), 10)
    contour = semicircle(1.0)
    rows = section_table(contour, kr, n_panels=args.panels)
    csv_path = os.path.join(args.out, "semicircle_coefficients.csv")
    png_path = os.path.join(args.out, "semicircle_coefficients.png")
    write_csv_file(rows, SECTION_COLUMNS, csv_path)
    ref = _ursell_reference(kr)
    plot_section(rows, png_path, f"Half-immersed circular cylinder, {args.panels} panels, irregular frequencies removed", ref)
    out.write(f"wrote {csv_path}\nwrote {png_path}\n")
    from hydro.figures import figures_2d

    for path in figures_2d(os.path.join(args.out, "figures"), which=(2, 3)):
        out.write(f"wrote {path}\n")
    if ref is not None:
        out.write("max relative deviation from Ursell's multipole solution (KR 0.05-3.0 | 3.0-5.0):\n")
        lo = kr <= 3.0 + 1e-9
        for name, col in (("a_sway", 2), ("b_sway", 3), ("a_heave", 4), ("b_heave", 5)):
            dev = np.abs(rows[:, col] / ref[name] - 1)
            out.write(f"  {name:8s} {100 * dev[lo].max():6.3f} % | {100 * dev[~lo].max():6.3f} %\n")
    # the S-175 at Fn = 0.15, zero drift: RAOs in head and beam waves
    from hydro.ship import load_ship
    from hydro.strip.seakeeping import Seakeeping
    from hydro.strip.report import plot_rao, rao_columns, rao_table

    sk = Seakeeping(load_ship("s175"), 0.15, roll_damping=args.roll_damping)
    rao_rows = rao_table(sk, [0.0, 90.0], np.round(np.arange(0.3, 3.0001, 0.05), 10))  # roll peak at 2.64
    rao_csv = os.path.join(args.out, "s175_rao_fn015.csv")
    rao_png = os.path.join(args.out, "s175_rao_fn015.png")
    write_csv_file(rao_rows, rao_columns(), rao_csv)
    plot_rao(rao_rows, rao_png, f"S-175, Fn = 0.15, zero drift (roll damping: {args.roll_damping})")
    out.write(f"wrote {rao_csv}\nwrote {rao_png}\n")
    beam = rao_rows[rao_rows[:, 0] == 90.0]
    head = rao_rows[rao_rows[:, 0] == 0.0]
    cols = rao_columns()
    # the drift table and the paper's Figs. 6-15
    from hydro.figures import figures_ship
    from hydro.tables.table import build_tables, save_tables

    lam_t = np.linspace(0.2, 3.0, 40)  # down to 0.2: the time-domain demo sea keeps ~98 % of its energy
    om_t = np.sort(np.sqrt(2 * math.pi * sk.ship.g / (lam_t * sk.ship.lpp)))
    tab = build_tables(sk.ship, [0.15], om_t, np.arange(0.0, 180.0001, 15.0), roll_damping=args.roll_damping)
    tab_path = os.path.join(args.out, "s175_fn015.npz")
    save_tables(tab, tab_path)
    out.write(f"wrote {tab_path}\n")
    for path in figures_ship(os.path.join(args.out, "figures"), roll_damping=args.roll_damping):
        out.write(f"wrote {path}\n")
    # a 10-minute irregular beam-sea simulation of the S-175 drifting at beta0 = -5 deg (time-domain model)
    sim_args = argparse.Namespace(tables=tab_path, duration=600.0, dt=0.05, waves="jonswap:hs=3,tp=10,dir=90",
                                  drift_angle=-5.0, heading_deg=0.0, seed=1,
                                  out=os.path.join(args.out, "s175_simulation.csv"),
                                  plot=os.path.join(args.out, "s175_simulation.png"))
    cmd_simulate(sim_args, out)
    out.write(f"wrote {sim_args.plot}\n")
    # the same sea state through the FMU (fmpy) and through the ROS 2 node (faster than real time, MCAP log),
    # and the log read back and replayed
    from fmu.demo import run_demo as fmu_demo

    fs = fmu_demo(tab_path, args.out)
    for key in ("fmu", "csv", "png"):
        out.write(f"wrote {fs[key]}\n")
    out.write(f"FMU via fmpy: {fs['real_time_factor']:.0f}x real time, largest difference from the native model "
              f"{fs['max_rel_diff_vs_native']:.1e} (relative); heave std {fs['heave_std_m']:.3f} m, roll std "
              f"{fs['roll_std_deg']:.2f} deg\n")
    from ros2_node.node import run_demo as node_demo
    from ros2_node.replay import read_log, replay

    mcap_path = os.path.join(args.out, "s175_node_run.mcap")
    ns = node_demo(tab_path, mcap_path, duration_s=600.0)
    out.write(f"wrote {ns['mcap_path']} ({ns['messages']} messages, node {ns['realtime_factor']:.0f}x real time)\n")
    log = read_log(ns["mcap_path"])
    bad = [m for m in log.messages if m.decoded is None]
    out.write(f"read back {len(log.messages)} messages on {len(log.topics)} topics "
              f"({', '.join(f'{k} {v}' for k, v in sorted(log.counts.items()))}); undecodable: {len(bad)}\n")
    rs = replay(ns["mcap_path"], rate=100.0, log=log)  # the log just read: replay publishes its raw CDR bytes
    out.write(f"replayed {rs['messages']} messages at 100x: logged span {rs['log_span_s']:.1f} s, replayed in "
              f"{rs['replay_span_s']:.2f} s\n")
    out.write(f"S-175 Fn 0.15: head-sea heave peak {head[:, cols.index('heave_amp')].max():.3f} at lambda/L "
              f"{head[np.argmax(head[:, cols.index('heave_amp')]), 1]:.2f}; pitch max "
              f"{head[:, cols.index('pitch_amp')].max():.3f}; beam-sea roll max "
              f"{beam[:, cols.index('roll_amp')].max():.3f} (|xi4|/(ha nu)) at lambda/L "
              f"{beam[np.argmax(beam[:, cols.index('roll_amp')]), 1]:.2f}\n")
    return 0


def cmd_figures(args, out=None):
    """Regenerate the calculated parts of the paper's figures (PNG + CSV)."""
    from hydro.figures import AVAILABLE, figures_2d, figures_ship

    out = out or sys.stdout
    which = AVAILABLE if args.only is None else tuple(int(v) for v in parse_float_list(args.only, "--only"))
    bad = [w for w in which if w not in AVAILABLE]
    if bad:
        raise CliError(f"--only: figure(s) {bad} not available yet (available: {list(AVAILABLE)})")
    paths = []
    if any(w in (2, 3) for w in which):
        paths += figures_2d(args.out, which=[w for w in which if w in (2, 3)])
    if any(w >= 6 for w in which):
        paths += figures_ship(args.out, which=[w for w in which if w >= 6], roll_damping=args.roll_damping,
                              encounter=_encounter(args))
    for path in paths:
        out.write(f"wrote {path}\n")
    return 0


def _ship_from_args(args):
    """The ship of --ship (built-in name or TOML file) with the loading overrides applied."""
    import dataclasses

    from hydro.ship import load_ship

    try:
        ship = load_ship(args.ship)
    except FileNotFoundError as exc:
        raise CliError(f"--ship: {exc}") from None
    hs = ship.hydrostatics
    changes = {}
    if args.kg is not None and args.gm is not None:
        raise CliError("give at most one of --kg and --gm")
    if args.kg is not None:
        changes.update(kg=args.kg, gm=hs.km_t - args.kg)
    if args.gm is not None:
        changes.update(gm=args.gm, kg=hs.km_t - args.gm)
    if changes and changes["gm"] <= 0:
        raise CliError(f"GM = KM_T - KG = {changes['gm']:.3f} m <= 0: the ship is unstable in roll")
    if args.kxx is not None:
        changes.update(kxx=args.kxx, roll_period=None)
    if args.kyy is not None:
        changes.update(kyy=args.kyy)
    return dataclasses.replace(ship, **changes) if changes else ship


def _seakeeping_from_args(args, drift=False):
    from hydro.strip.seakeeping import Seakeeping

    fn = _single_fn(args)
    ship = _ship_from_args(args)
    return Seakeeping(ship, fn, roll_damping=args.roll_damping, roll_amplitude=math.radians(args.roll_amplitude),
                      roll_damping_fraction=args.roll_damping_fraction, workers=args.workers, drift=drift)


def _single_fn(args) -> float:
    v = parse_float_list(str(args.fn), "--fn")
    if v.size != 1:
        raise CliError(f"--fn: one Froude number expected here, got {args.fn!r}")
    if abs(v[0]) > 0.6:
        raise CliError(f"--fn {v[0]:g} is outside -0.6 .. 0.6 (strip theory)")
    return float(v[0])


def _drifts(args, table=None):
    """The --drift angles beta0 [deg] (None without --drift), each checked against the first-order limit or, with a
    table, against the table's drift range (hydro.drift.Drift.checked: one rule for every path)."""
    if args.drift is None:
        return None
    from hydro.drift import Drift, DriftRangeError
    from hydro.strip.drift_strip import drift_credibility

    d = parse_float_list(args.drift, "--drift")
    try:
        for b in d:
            if table is None:
                Drift.checked(float(b))
            else:
                table.drift(float(b))
    except DriftRangeError as exc:
        raise CliError(f"--drift: {exc}") from None

    for msg in drift_credibility(d, 0.0):
        print(f"hydro: warning: {msg}", file=sys.stderr)
    return d


def _on_grid(values, grid, name):
    idx = []
    for v in values:
        k = int(np.argmin(np.abs(grid - v)))
        if abs(grid[k] - v) > 1e-6 * max(1.0, abs(v)):
            raise CliError(f"{name}: {v:g} is not on the table grid (available: "
                           f"{', '.join(f'{g:g}' for g in grid[:12])}{' ...' if grid.size > 12 else ''})")
        idx.append(k)
    return idx


def _table_for_args(args):
    """The table of --tables and the index of the requested --fn in it."""
    from hydro.tables.table import load_tables

    t = load_tables(args.tables)
    fn = _single_fn(args)
    if not np.any(np.isclose(t.fn, fn)):
        raise CliError(f"--fn {fn:g} is not in the table {args.tables!r} (Fn = {list(t.fn)})")
    return t, int(np.argmin(np.abs(t.fn - fn)))


def _headings(text):
    h = parse_float_list(text, "--heading")
    if np.any(np.abs(h) > 360):
        raise CliError("--heading: values in degrees within -360 .. 360")
    return h


def _encounter(args) -> str:
    """The drift treatment of the encounter-frequency shift (hydro.strip.response): exact unless
    --paper-first-order asks for the paper's strict O(tau) result."""
    return "first_order" if getattr(args, "paper_first_order", False) else "exact"


def _response(args, omega_of_ship, headings_by_table):
    """The FrequencyResponse of the solver or, with --tables, of the table; the checked drift angles."""
    from hydro.strip.response import solver_response, table_response

    if args.tables:
        t, f = _table_for_args(args)
        drifts = _drifts(args, t)
        hi, oi = headings_by_table(t)
        return table_response(t, f, hi, oi, drifts, _encounter(args))
    headings = _headings(args.heading)
    drifts = _drifts(args)
    sk = _seakeeping_from_args(args, drift=drifts is not None)
    return solver_response(sk, omega_of_ship(sk), headings, drifts, _encounter(args)), sk


def cmd_rao(args, out=None):
    """Motion RAOs of a ship: one row per (heading, lambda/L), or per (drift, heading, lambda/L) with --drift."""
    from hydro.strip.report import plot_rao
    from hydro.strip.response import rao_columns, rao_rows

    out = out or sys.stdout
    given = args.wavelength_ratio is not None
    lam = parse_float_list(args.wavelength_ratio if given else "0.3:2.0:0.05", "--wavelength-ratio")
    if np.any(lam <= 0):
        raise CliError("--wavelength-ratio: values must be > 0")

    def by_table(t):
        hi = _on_grid(_headings(args.heading), t.chi_deg, "--heading")
        return hi, (_on_grid(lam, t.lambda_over_l, "--wavelength-ratio") if given else range(t.omega.size))

    res = _response(args, lambda sk: np.sqrt(2 * math.pi * sk.ship.g / (lam * sk.ship.lpp)), by_table)
    r, sk = res if isinstance(res, tuple) else (res, None)
    rows = rao_rows(r)
    cols = (["drift_deg"] if r.drift else []) + rao_columns()
    if sk is None or r.drift or args.csv or not args.plot:
        write_csv(rows, cols, out)
    if args.plot and sk is not None and not r.drift:
        plot_rao(rows, args.plot, f"{sk.ship.name}, Fn = {sk.fn:g}, zero drift")
    return 0


def cmd_coefficients(args, out=None):
    """Added mass, damping and exciting forces against nu L in the paper's section 5 normalisation (--drift, --tables;
    with --tables at the table's own frequencies, nu L = omega^2 L / g)."""
    from hydro.strip.response import coefficient_columns, coefficient_rows

    out = out or sys.stdout
    nul = parse_float_list(args.nu_l, "--nu-l")
    if np.any(nul <= 0):
        raise CliError("--nu-l: values must be > 0")

    def by_table(t):
        return _on_grid(_headings(args.heading), t.chi_deg, "--heading"), range(t.omega.size)

    res = _response(args, lambda sk: np.sqrt(sk.ship.g * (nul / sk.ship.lpp)), by_table)
    if isinstance(res, tuple):  # the solver: rows per (heading, drift, nu L), at the requested nu L
        rows = coefficient_rows(res[0], order="chi", nu_l=nul)
        r = res[0]
    else:
        r = res
        rows = coefficient_rows(r, order="beta0")
    write_csv(rows, (["drift_deg"] if r.drift else []) + coefficient_columns(), out)
    return 0


def cmd_tables(args, out=None):
    """Precompute the (Fn, chi, omega) tables with the drift dependence (one .npz file, numpy-readable)."""
    from hydro.tables.table import build_tables, save_tables

    out = out or sys.stdout
    fns = parse_float_list(str(args.fn), "--fn")
    if np.any(np.abs(fns) > 0.6):
        raise CliError("--fn: Froude numbers must lie within -0.6 .. 0.6")
    lam = parse_float_list(args.wavelength_ratio, "--wavelength-ratio")
    if np.any(lam <= 0):
        raise CliError("--wavelength-ratio: values must be > 0")
    drifts = _drifts(args)
    ship = _ship_from_args(args)
    omega = np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp))
    order = np.argsort(omega)
    t = build_tables(ship, fns, omega[order], _headings(args.heading), beta0_deg=drifts,
                     roll_damping=args.roll_damping, workers=args.workers)
    save_tables(t, args.out)
    out.write(f"wrote {args.out} (Fn {[float(v) for v in fns]}, {t['chi_deg'].size} headings, {t['omega'].size} "
              f"frequencies, drift angles {[float(v) for v in t['beta0_deg']]} deg)\n")
    return 0


def _parse_waves(text, heading_deg, seed):
    """'none' | 'regular:amp=A,period=T,dir=CHI[,ramp=R]' | 'jonswap:hs=H,tp=T,dir=CHI[,gamma=G][,s=S][,n=N][,ramp=R]'
    | 'pm:hs=H,tp=T,dir=CHI[,s=S][,n=N][,ramp=R]'; dir is the wave direction relative to the ship (0 head, 90 from
    port). Returns (hydro.timedomain.simulation wave spec or None, ramp duration [s])."""
    from hydro.timedomain.simulation import IrregularSeaSpec, RegularWaveSpec, relative_wave_direction

    text = text.strip()
    if text == "none":
        return None, 0.0
    kind, _, rest = text.partition(":")
    opts = {}
    for part in filter(None, rest.split(",")):
        k, eq, v = part.partition("=")
        if not eq:
            raise CliError(f"--waves: expected key=value in {part!r}")
        try:
            opts[k.strip()] = float(v)
        except ValueError:
            raise CliError(f"--waves: {k.strip()} must be a number, got {v!r}") from None
    mu = relative_wave_direction(heading_deg, opts.pop("dir", 0.0))  # compass direction the waves come from
    ramp = opts.pop("ramp", 30.0)
    try:
        if kind == "regular":
            spec = RegularWaveSpec(opts.pop("amp"), opts.pop("period"), direction_deg=mu)
        elif kind in ("jonswap", "pm"):
            n = opts.pop("n", 200.0)
            if n != int(n) or n < 1:
                raise CliError(f"--waves: n must be a positive integer, got {n:g}")
            spec = IrregularSeaSpec(hs=opts.pop("hs"), tp=opts.pop("tp"), direction_deg=mu, spectrum=kind,
                                    gamma=opts.pop("gamma", 3.3) if kind == "jonswap" else 1.0,
                                    spreading_s=opts.pop("s", 0.0), n_frequencies=int(n), seed=int(seed))
        else:
            raise CliError(f"--waves: unknown kind {kind!r} (none, regular, jonswap, pm)")
    except KeyError as exc:
        raise CliError(f"--waves: missing {exc.args[0]!r} in {text!r}") from None
    if opts:
        raise CliError(f"--waves: unknown keys {sorted(opts)} in {text!r}")
    return spec, ramp


SIM_COLUMNS = ["t", "north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r",
               "wave_elevation", "sway", "heave"]


def cmd_memory(args, out=None):
    """The fluid-memory fit of a table file: the infinite-frequency estimate (Ogilvie fit of A_inf, B_inf, D) and,
    per significant coupling, the order of its state-space model and its fit quality (R2 of the real and imaginary
    parts of K^(omega) and of K(t)), with passivity of the diagonal couplings."""
    from hydro.timedomain import memory as rm
    from hydro.tables.table import load_tables

    out = out or sys.stdout
    if not 0 < args.r2 < 1:
        raise CliError(f"--r2 must lie in (0, 1), got {args.r2}")
    t = load_tables(args.tables)
    if not 0 <= args.fn_index < t.fn.size:
        raise CliError(f"--fn-index {args.fn_index} outside the table's {t.fn.size} Froude number(s)")
    w, A, B = t.omega_grid, t.A_grid[args.fn_index], t.B_grid[args.fn_index]
    est = rm.estimate_infinite_frequency(w, A, B, A_inf_hint=t.A_inf[args.fn_index])
    ss = rm.fit_state_space(w, A, B, est.A_inf, est.B_inf, D=est.D, r2_target=args.r2, max_order=args.max_order)
    out.write(f"{t.metadata['ship']['name']} Fn {t.fn[args.fn_index]:g}: infinite-frequency estimate "
              f"(A_inf against the strip theory's own value: 'hint')\n{est.report()}\n\n")
    out.write(f"state-space memory, target R2 >= {args.r2:g}, order <= {args.max_order}\n{ss.report()}\n")
    short = [r[0] for r in ss.table() if min(r[2], r[3]) < args.r2]
    worst = min(min(r[2], r[3]) for r in ss.table())
    out.write(f"couplings below the target (largest order or passivity reached first): "
              f"{', '.join(short) if short else 'none'}\nlowest R2 of a coupling: {worst:.6f}\n")
    return 0


def cmd_simulate(args, out=None):
    """Time-domain simulation from a table file (Cummins equation with fluid memory); CSV of the outputs."""
    from hydro.timedomain.model import InputError

    out = out or sys.stdout
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise CliError(f"--duration must be a positive number of seconds, got {args.duration}")
    if not (math.isfinite(args.dt) and 0 < args.dt <= 1.0):
        raise CliError(f"--dt must lie in (0, 1] s, got {args.dt}")
    from hydro.timedomain.simulation import ShipSimulation

    drift = float(args.drift_angle)
    spec, ramp = _parse_waves(args.waves, args.heading_deg, args.seed)
    try:
        sim = ShipSimulation.from_file(args.tables, dt=args.dt, heading_deg=args.heading_deg, beta0_deg=drift)
        sim.set_waves(spec, ramp_s=ramp)
    except InputError as exc:
        raise CliError(str(exc)) from None
    t = sim.tables
    kept = sim.sea_energy_fraction()
    if kept < 0.995:
        print(f"hydro: warning: the table covers {t.omega[0]:.3f}-{t.omega[-1]:.3f} rad/s; the sea state keeps "
              f"{100 * kept:.1f} % of its spectral energy (build the table with a wider --wavelength-ratio range to "
              "keep more)", file=sys.stderr)
    n = int(round(args.duration / args.dt))
    rows = np.zeros((n + 1, len(SIM_COLUMNS)))

    def row(o):
        return [o.t, o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r,
                o.wave_elevation, o.motions[0], o.motions[1]]

    rows[0] = row(sim.outputs())
    show = sys.stderr.isatty() or n > 20000
    for k in range(1, n + 1):
        rows[k] = row(sim.advance_to(k * args.dt))
        if show and k % max(1, n // 50) == 0:
            from hydro.tables.table import _progress

            _progress(k, n, "simulate")
    if args.out:
        write_csv_file(rows, SIM_COLUMNS, args.out)
        out.write(f"wrote {args.out} ({n} steps of {args.dt:g} s)\n")
    else:
        write_csv(rows, SIM_COLUMNS, out)
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axs = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
        for ax, (name, scale, unit) in zip(axs.ravel(), [("wave_elevation", 1, "m"), ("heave", 1, "m"),
                                                          ("sway", 1, "m"), ("roll", 180 / math.pi, "deg"),
                                                          ("pitch", 180 / math.pi, "deg"), ("yaw", 180 / math.pi, "deg")]):
            c = SIM_COLUMNS.index(name)
            ax.plot(rows[:, 0], rows[:, c] * scale, lw=0.8)
            ax.set_ylabel(f"{name} [{unit}]")
            ax.grid(alpha=0.3)
        axs[-1, 0].set_xlabel("t [s]")
        axs[-1, 1].set_xlabel("t [s]")
        fig.suptitle(f"{t.metadata['ship']['name']}: waves {args.waves}, drift {drift:g} deg")
        atomic_savefig(fig, args.plot)
    return 0


def _add_ship_options(p):
    p.add_argument("--ship", default="s175", help="built-in ship name (s175) or a ship file (TOML; docs/theory/hull.md)")
    p.add_argument("--fn", default="0.15", help="Froude number U/sqrt(g Lpp) (default 0.15; hydro tables: a list)")
    p.add_argument("--heading", default="0,90", help="wave directions chi [deg]: 0 head, 90 beam, 180 following")
    p.add_argument("--kg", type=float, help="override KG [m above base]")
    p.add_argument("--gm", type=float, help="override GM_T [m]")
    p.add_argument("--kxx", type=float, help="override the roll radius of gyration [m] (instead of the roll period)")
    p.add_argument("--kyy", type=float, help="override the pitch radius of gyration [m]")
    p.add_argument("--roll-damping", choices=["ikeda", "critical", "none"], default="ikeda",
                   help="viscous roll damping: Ikeda's method (default), a fraction of critical, or none")
    p.add_argument("--roll-amplitude", type=float, default=5.0,
                   help="roll amplitude [deg] of the equivalent linearisation (Ikeda; default 5)")
    p.add_argument("--roll-damping-fraction", type=float, default=0.05, help="fraction of critical (default 0.05)")
    p.add_argument("--workers", type=int, default=None, help="worker processes for the 2D solves (default: all cores)")
    p.add_argument("--csv", action="store_true", help="print CSV (the default output)")
    p.add_argument("--drift", default=None, help="drift angles beta0 [deg], the paper's sign (V0 = -U beta0, "
                                                 "beta0 < 0 drifts to starboard): e.g. 5,0,-5,-10; within +-20 deg, "
                                                 "with --tables within the table's drift range; adds a drift_deg "
                                                 "column")
    p.add_argument("--tables", default=None, help="read a table file (hydro tables) instead of solving")


def _add_encounter_option(p):
    p.add_argument("--paper-first-order", action="store_true",
                   help="with --drift: the paper's strict first-order result about the encounter frequency without "
                        "drift (default: the encounter-frequency shift taken exactly, only the lateral current "
                        "linearised, as in the time-domain model; docs/theory/drift_strip.md section 7)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="hydro", description="Strip method for a laterally drifting ship in waves.")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")

    s = sub.add_parser("section", help="2D section added mass and damping (zero speed)",
                       description="Sectional added mass and damping of a 2D section, in the paper's Fig. 2 "
                                   "normalisation (a/rho(2b)^2, b/rho omega(2b)^2; b = waterline half-breadth).")
    s.add_argument("--shape", choices=["semicircle", "rectangle", "lewis"], help="built-in shape (default semicircle)")
    s.add_argument("--radius", type=_positive("--radius"), help="semicircle radius [m] (default 1)")
    s.add_argument("--beam", type=_positive("--beam"), help="beam B [m] (rectangle, lewis)")
    s.add_argument("--draft", type=_positive("--draft"), help="draft T [m] (rectangle, lewis)")
    s.add_argument("--area-coefficient", type=_positive("--area-coefficient"), help="sectional area coefficient (lewis)")
    s.add_argument("--contour", help="CSV file of y,z points (z down): keel->waterline half contour or full contour")
    s.add_argument("--kr", default="0.1:3.0:0.1", help="K b values: 'a,b,c' or 'start:stop:step' (default 0.1:3.0:0.1)")
    s.add_argument("--panels", type=int, default=40, help="number of panels on the whole contour (default 40)")
    s.add_argument("--lid", type=int, default=None, help="interior free-surface points for irregular-frequency removal "
                                                       "(default max(6, panels/5); 0 disables the removal)")
    s.add_argument("--roll-centre-z", type=float, default=0.0, help="roll axis depth below the waterline [m] (default 0)")
    s.add_argument("--tau0", type=float, default=None,
                   help="lateral drift tau0 = V0 omega/g: adds tau0 times the O(tau) parts to the coefficients and "
                        "appends all couplings and the O(tau) parts (columns *_tau) to the CSV")
    s.add_argument("--nu0", type=float, default=0.0,
                   help="transverse wave number nu0 = nu sin(chi - psi0) [1/m] of the drift problem (default 0)")
    s.add_argument("--csv", action="store_true", help="print CSV with a header line")
    s.add_argument("--plot", metavar="FILE.png", help="plot a and b against omega'")
    s.set_defaults(func=cmd_section)

    r = sub.add_parser("rao", help="ship motion RAOs (strip theory; --drift for drift angles, --tables to read a table)",
                       description=cmd_rao.__doc__)
    _add_ship_options(r)
    r.add_argument("--wavelength-ratio", default=None, help="lambda/L values: 'a,b' or 'start:stop:step' "
                                                          "(default 0.3:2.0:0.05; with --tables the table's)")
    r.add_argument("--plot", metavar="FILE.png", help="plot the amplitudes against lambda/L")
    _add_encounter_option(r)
    r.set_defaults(func=cmd_rao)

    c = sub.add_parser("coefficients", help="3D added mass, damping, exciting forces vs nu L",
                       description=cmd_coefficients.__doc__)
    _add_ship_options(c)
    c.add_argument("--nu-l", default="1:20:0.5", help="nu L values (wave number times Lpp), default 1:20:0.5")
    _add_encounter_option(c)
    c.set_defaults(func=cmd_coefficients)

    mm = sub.add_parser("memory", help="fluid-memory fit of a table file, per coupling", description=cmd_memory.__doc__)
    mm.add_argument("--tables", required=True, help="table file from hydro tables")
    mm.add_argument("--fn-index", type=int, default=0, help="which Froude number of the table (default 0)")
    mm.add_argument("--r2", type=float, default=0.99999, help="target R2 per coupling (default 0.99999, the model's)")
    mm.add_argument("--max-order", type=int, default=20, help="largest order per coupling (default 20)")
    mm.set_defaults(func=cmd_memory)

    sm = sub.add_parser("simulate", help="time-domain simulation from a table file", description=cmd_simulate.__doc__)
    sm.add_argument("--tables", required=True, help="table file from hydro tables")
    sm.add_argument("--duration", type=float, default=600.0, help="simulated time [s] (default 600)")
    sm.add_argument("--dt", type=float, default=0.05, help="time step [s] (default 0.05)")
    sm.add_argument("--waves", default="jonswap:hs=3,tp=10,dir=90",
                    help="none | regular:amp=,period=,dir= | jonswap:hs=,tp=,dir=[,gamma=,s=,n=] | pm:hs=,tp=,dir= "
                         "(dir relative to the ship: 0 head, 90 from port)")
    sm.add_argument("--drift", dest="drift_angle", type=float, default=0.0, help="drift angle beta0 [deg]")
    sm.add_argument("--heading", dest="heading_deg", type=float, default=0.0, help="heading [deg from north]")
    sm.add_argument("--seed", type=int, default=1, help="random seed of the irregular sea (default 1)")
    sm.add_argument("--out", help="CSV output file (default: standard output)")
    sm.add_argument("--plot", metavar="FILE.png", help="plot the time series")
    sm.set_defaults(func=cmd_simulate)

    t = sub.add_parser("tables", help="precompute A, B, C, F, RAOs over (Fn, chi, omega) with drift",
                       description=cmd_tables.__doc__)
    _add_ship_options(t)
    t.set_defaults(drift="5,0,-5,-10", heading="0:180:15")
    t.add_argument("--wavelength-ratio", default="0.3:3.0:0.0692307692", help="lambda/L values (default 40 in 0.3-3.0)")
    t.add_argument("--out", required=True, help="output .npz file")
    t.set_defaults(func=cmd_tables)

    f = sub.add_parser("figures", help="regenerate the paper's figures (PNG + CSV)", description=cmd_figures.__doc__)
    f.add_argument("--out", default="out/figures", help="output directory (default out/figures)")
    f.add_argument("--only", default=None, help="comma-separated figure numbers (default: all available)")
    f.add_argument("--roll-damping", choices=["ikeda", "critical", "none"], default="ikeda",
                   help="viscous roll damping of the S-175 figures (default ikeda)")
    _add_encounter_option(f)
    f.set_defaults(func=cmd_figures)

    d = sub.add_parser("demo", help="the main job: verification table and plots", description=cmd_demo.__doc__)
    d.add_argument("--out", default="out", help="output directory (default ./out)")
    d.add_argument("--panels", type=int, default=40, help="panels on the semicircle (default 40)")
    d.add_argument("--roll-damping", choices=["ikeda", "critical", "none"], default="ikeda",
                   help="viscous roll damping model of the S-175 RAOs (default ikeda)")
    d.set_defaults(func=cmd_demo)

    def cmd_fmu_build(args, out=None):  # the FMU adapter: fmu/build.py, fmu/README.md
        from fmu.build import cli_build

        return cli_build(args, out)

    fm = sub.add_parser("fmu", help="FMI 2.0 co-simulation FMU of the time-domain model (fmu/README.md)")
    fm_sub = fm.add_subparsers(dest="fmu_command", metavar="FMU_COMMAND", required=True)
    fb = fm_sub.add_parser("build", help="build ShipMotions.fmu from a table file",
                           description="Build the ShipMotions FMU (FMI 2.0 co-simulation, pythonfmu) with the table "
                                       "in its resources; see fmu/README.md for its variables.")
    fb.add_argument("--tables", required=True, help="table file from hydro tables (or hydro demo)")
    fb.add_argument("--out", default="ShipMotions.fmu", help="FMU file to write (default ShipMotions.fmu)")
    fb.set_defaults(func=cmd_fmu_build)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # argparse already printed its message (usage errors exit with 2, --help with 0)
        return int(exc.code or 0)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        if hasattr(args, "panels") and args.panels < 4:
            raise CliError(f"--panels must be at least 4, got {args.panels}")
        return args.func(args)
    except (CliError, GeometryError, ValueError, OSError) as exc:  # TableError is a ValueError
        print(f"hydro: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # pragma: no cover
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

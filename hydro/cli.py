"""Command-line interface: ``hydro <command> ...`` (see README.md for the contract of each command)."""

from __future__ import annotations

import argparse
import math
import os
import re
import sys

import numpy as np

from hydro import limits
from hydro.section.geometry import GeometryError
from hydro.io_utils import atomic_savefig, atomic_write_csv, write_csv

from hydro.section.report import BASE_COLUMNS as SECTION_COLUMNS
from hydro.section.report import drift_columns, plot_section, section_table, ursell_reference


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
            n = (stop - start) / step + 1e-9
            if n >= limits.MAX_LIST_VALUES:
                raise CliError(f"{name}: range {text!r} has {math.floor(n) + 1:.0f} values, more than the limit of "
                               f"{limits.MAX_LIST_VALUES} per list (hydro.limits)")
            vals = start + step * np.arange(int(math.floor(n)) + 1)
        else:
            if text.count(",") >= limits.MAX_LIST_VALUES:
                raise CliError(f"{name}: {text.count(',') + 1} values, more than the limit of "
                               f"{limits.MAX_LIST_VALUES} per list (hydro.limits)")
            vals = np.array([float(p) for p in text.split(",") if p.strip() != ""])
    except ValueError:
        raise CliError(f"{name}: cannot parse {text!r} (expected 'a,b,c' or 'start:stop:step')") from None
    if vals.size == 0:
        raise CliError(f"{name}: no values given")
    if not np.all(np.isfinite(vals)):
        raise CliError(f"{name}: values must be finite numbers, got {text!r}")
    return vals


def _number(name, lo=None, hi=None, integer=False, lo_open=False):
    """argparse type: a finite number (an integer with integer=True) within [lo, hi] ((lo, hi] with lo_open),
    the message naming the option."""
    def conv(text):
        try:
            v = int(text) if integer else float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be {'an integer' if integer else 'a number'}, got "
                                             f"{text!r}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{name} must be a finite number, got {text!r}")
        if (lo is not None and (v < lo or (lo_open and v == lo))) or (hi is not None and v > hi):
            rng = f"{'(' if lo_open else '['}{'-inf' if lo is None else f'{lo:g}'}, {'inf' if hi is None else f'{hi:g}'}]"
            raise argparse.ArgumentTypeError(f"{name} must lie in {rng}, got {text!r}")
        return v
    return conv


def check_output_paths(args):
    """Refuse an output path (--out, --plot) that is an input of the same command (--tables, --contour, --ship or
    the offsets file it names) or another output of it: writing it would destroy the input before or while it is
    read."""
    inputs = {}
    for opt in ("tables", "contour", "ship"):
        v = getattr(args, opt, None)
        if isinstance(v, str) and v and os.path.exists(v):
            inputs[os.path.realpath(v)] = f"--{opt}"
            if opt == "ship" and os.path.isfile(v):
                try:
                    from hydro.ship.shipfile import read_ship_file

                    inputs[os.path.realpath(read_ship_file(v).offsets)] = "the offsets file of --ship"
                except (ValueError, OSError):
                    pass  # reported when the ship is loaded
    outputs = {}
    for opt in ("out", "plot"):
        v = getattr(args, opt, None)
        if not (isinstance(v, str) and v):
            continue
        real = os.path.realpath(v)
        if real in inputs:
            raise CliError(f"--{opt} {v!r} is the input {inputs[real]}: refusing to overwrite an input")
        if real in outputs:
            raise CliError(f"--{opt} {v!r} is also {outputs[real]}: give two different output files")
        outputs[real] = f"--{opt}"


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
            ref = ursell_reference(kr)
        plot_section(rows, args.plot, contour.name, ref)
        out.write(f"wrote {args.plot}\n")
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
    if changes and changes["kg"] <= 0:
        raise CliError(f"--gm {args.gm:g}: KG = KM_T - GM = {changes['kg']:.3f} m <= 0 puts G below the keel")
    if args.kxx is not None:
        if args.kxx > ship.beam:
            raise CliError(f"--kxx {args.kxx:g} m exceeds the beam {ship.beam:g} m (typically 0.3 - 0.45 x beam)")
        changes.update(kxx=args.kxx, roll_period=None)
    if args.kyy is not None:
        if args.kyy > 0.5 * ship.lpp:
            raise CliError(f"--kyy {args.kyy:g} m exceeds half the length {0.5 * ship.lpp:g} m (typically 0.25 x lpp)")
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


def _response(args, omega_of_ship, headings_by_table, frequencies: tuple[str, int]):
    """The FrequencyResponse of the solver or, with --tables, of the table; the checked drift angles.
    frequencies: (option, number of values) of the frequency list, for the size check before any solving."""
    from hydro.strip.response import solver_response, table_response

    if args.tables:
        t, f = _table_for_args(args)
        drifts = _drifts(args, t)
        hi, oi = headings_by_table(t)
        return table_response(t, f, hi, oi, drifts, _encounter(args))
    headings = _headings(args.heading)
    drifts = _drifts(args)
    limits.check_wave_points({"--heading": headings.size, frequencies[0]: frequencies[1],
                              "--drift": 1 if drifts is None else drifts.size})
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

    res = _response(args, lambda sk: np.sqrt(2 * math.pi * sk.ship.g / (lam * sk.ship.lpp)), by_table,
                    ("--wavelength-ratio", lam.size))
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

    res = _response(args, lambda sk: np.sqrt(sk.ship.g * (nul / sk.ship.lpp)), by_table, ("--nu-l", nul.size))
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


def cmd_export(args, out=None):
    """Write a table file in another tool's format: NetCDF (Capytaine's layout), WEC-Sim BEMIO HDF5 or WAMIT
    .1/.3/.3fk/.3sc (docs/formats.md)."""
    from hydro.tables.export import FORMATS, SPLIT_UNAVAILABLE, export_tables, output_paths
    from hydro.tables import load_tables

    out = out or sys.stdout
    if args.format not in FORMATS:
        raise CliError(f"--format {args.format!r} is not one of {', '.join(FORMATS)}")
    if args.ulen is not None and args.format != "wamit":
        raise CliError("--ulen applies to --format wamit only")
    paths = output_paths(args.out, args.format)
    for path in paths:  # the files a format derives from --out (WAMIT: <stem>.1, .3, .3fk, .3sc) against the input
        if os.path.realpath(path) == os.path.realpath(args.tables):
            raise CliError(f"--out {args.out!r} writes {path!r}, the input --tables: refusing to overwrite an input")
    t = load_tables(args.tables)
    if not t.has_excitation_parts:
        what = ("the Froude-Krylov and scattering files .3fk, .3sc" if args.format == "wamit"
                else "Froude-Krylov and diffraction parts")
        print(f"hydro: warning: {args.tables}: {what} {SPLIT_UNAVAILABLE}", file=sys.stderr)
    opts = {"ulen": args.ulen} if args.ulen is not None else {}
    for p in export_tables(t, args.out, args.format, drift_deg=args.drift, fn_index=args.fn_index, **opts):
        out.write(f"wrote {p}\n")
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
        if not math.isfinite(opts[k.strip()]):
            raise CliError(f"--waves: {k.strip()} must be a finite number, got {v.strip()!r}")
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


def _manoeuvre_coefficients(ship_name):
    """The manoeuvring coefficient set a ship file names ([manoeuvring]), with its loading applied."""
    from hydro.manoeuvring import load_coefficients, loading_from_ship
    from hydro.ship import ShipFileError, load_ship

    try:
        ship = load_ship(ship_name)
    except ShipFileError as exc:
        raise CliError(str(exc)) from None
    if not ship.manoeuvring:
        raise CliError(f"--ship {ship_name}: the ship file names no manoeuvring model (a [manoeuvring] table with "
                       "'coefficients' and 'loading')")
    coeffs = load_coefficients(ship.manoeuvring["coefficients"])
    return loading_from_ship(coeffs, ship) if ship.manoeuvring["loading"] == "ship" else coeffs


def _manoeuvre_kind(args):
    if (args.turning_circle is None) == (args.zigzag is None):
        raise CliError("give one of --turning-circle DEG and --zigzag DEG/DEG")
    if args.turning_circle is not None:
        return "turning_circle", float(args.turning_circle), 0.0
    rud, sep, psi = args.zigzag.partition("/")
    try:
        return "zigzag", float(rud), float(psi if sep else rud)
    except ValueError:
        raise CliError(f"--zigzag: expected RUDDER/HEADING in degrees (e.g. 10/10), got {args.zigzag!r}") from None


def cmd_manoeuvre(args, out=None):
    """Standard manoeuvres of the manoeuvring model (docs/theory/manoeuvring.md): a turning circle or a zig-zag,
    in calm water (the manoeuvring model alone) or in waves (--tables and --waves: the steered ship with its
    wave-frequency motions, docs/theory/coupling.md). Writes a CSV of the time histories, a PNG (track and time
    histories) with --plot, and prints the manoeuvre's figures."""
    from hydro.manoeuvring import plot_manoeuvre, turning_circle, zigzag
    from hydro.manoeuvring.manoeuvres import COLUMNS

    out = out or sys.stdout
    kind, rudder, psi = _manoeuvre_kind(args)
    for name, v in (("--duration", args.duration), ("--dt", args.dt), ("--rpm", args.rpm), ("--heading", args.heading)):
        if v is not None and not math.isfinite(v):
            raise CliError(f"{name} must be a finite number, got {v}")
    coeffs = _manoeuvre_coefficients(args.ship)
    duration = args.duration if args.duration is not None else (1200.0 if kind == "turning_circle" else 600.0)
    waves = args.waves is not None and args.waves.strip() != "none"
    if waves and not args.tables:
        raise CliError("--waves needs --tables (the seakeeping tables of the ship, several speeds recommended)")
    columns = list(COLUMNS)
    if not waves and not args.tables:
        rpm = args.rpm if args.rpm is not None else 80.0
        if kind == "turning_circle":
            res = turning_circle(coeffs, rudder, rpm, dt=args.dt, duration=duration, heading_deg=args.heading)
        else:
            res = zigzag(coeffs, rudder, psi, rpm, dt=args.dt, duration=duration, heading_deg=args.heading)
        rows = res.to_rows()
        sea = "calm water"
    else:
        from hydro.coupled import WAVE_COLUMNS, SteeredShipSimulation, steered_manoeuvre
        from hydro.timedomain.model import InputError

        spec, ramp = _parse_waves(args.waves or "none", args.heading, args.seed)
        try:
            sim = SteeredShipSimulation.from_file(args.tables, coefficients=coeffs, loading="source", dt=args.dt,
                                                  heading_deg=args.heading, rpm=args.rpm)
            sim.set_waves(spec, ramp_s=ramp)
            sim.advance_to(max(ramp, 0.0) + 60.0)  # the sea switched on and a minute of straight run first
            res = steered_manoeuvre(sim, kind, rudder, psi, duration)
        except InputError as exc:
            raise CliError(str(exc)) from None
        rows = [r + tuple(map(float, w)) for r, w in zip(res.to_rows(), res.params["wave_rows"])]
        columns += list(WAVE_COLUMNS)
        sea = f"waves {args.waves}"
        for w in sim.warnings:
            print(f"hydro: warning: {w}", file=sys.stderr)
    atomic_write_csv(args.out, columns, rows, full_precision=True)
    out.write(f"wrote {args.out} ({len(rows)} rows)\n")
    if args.plot:
        plot_manoeuvre(res, args.plot)
        out.write(f"wrote {args.plot}\n")
    figs = res.figures()
    title = (f"turning circle, rudder {rudder:g} deg" if kind == "turning_circle"
             else f"zig-zag {rudder:g}/{psi:g}") + f", {res.rpm:g} rpm, {sea} ({coeffs.name})"
    out.write(title + "\n")
    for k, v in figs.items():
        out.write(f"  {k:28s} {v:.6g}\n")
    return 0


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
    red = rm.balanced_truncation(ss.Ar, ss.Br, ss.Cr, w)
    out.write(f"balanced truncation (the memory the time-domain model steps): {red.order_before} -> {red.order} "
              f"states, every coupling's response kept to {rm.REDUCTION_RTOL:g} of its own size (largest change "
              f"{red.max_relative_change:.2e}; Hankel bound {red.bound:.2e} in the scaled norm)\n")
    return 0


def cmd_simulate(args, out=None):
    """Time-domain simulation from a table file (Cummins equation with fluid memory); CSV of the outputs, streamed
    row by row (flat memory for any duration; Ctrl-C keeps the rows computed so far as a valid CSV)."""
    from hydro.timedomain.model import InputError
    from hydro.timedomain.simulation import RUN_COLUMNS, ShipSimulation, iter_run, plot_run

    out = out or sys.stdout
    if not (math.isfinite(args.duration) and args.duration > 0):
        raise CliError(f"--duration must be a positive number of seconds, got {args.duration}")
    if not (math.isfinite(args.dt) and 0 < args.dt <= 1.0):
        raise CliError(f"--dt must lie in (0, 1] s, got {args.dt}")
    limits.check_run_length(args.duration, args.dt)
    drift = float(args.drift_angle)
    spec, ramp = _parse_waves(args.waves, args.heading_deg, args.seed)
    from hydro.tables import load_tables
    from hydro.timedomain.simulation import check_wave_spec

    try:
        table = load_tables(args.tables)  # the inputs against the table first: the memory fit takes seconds
        table.drift(drift)
        check_wave_spec(table, spec)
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
    show = sys.stderr.isatty() or n > 20000
    from hydro.tables.table import _progress

    rows = iter_run(sim, args.duration, args.dt, progress=(lambda k, m: _progress(k, m, "simulate")) if show else None)
    stride = max(1, n // 100_000)  # the plot keeps at most ~100 000 points of any run
    kept_rows = []
    if args.out:
        from hydro.io_utils import StreamingCsv

        with StreamingCsv(args.out, RUN_COLUMNS) as w:
            for k, row in enumerate(rows):
                w.write(row)
                if args.plot and k % stride == 0:
                    kept_rows.append(row)
        out.write(f"wrote {args.out} ({n} steps of {args.dt:g} s)\n")
    else:
        out.write(",".join(RUN_COLUMNS) + "\n")
        from hydro.io_utils import format_row

        for k, row in enumerate(rows):
            out.write(format_row(row, full_precision=True))
            if args.plot and k % stride == 0:
                kept_rows.append(row)
    if args.plot:
        plot_run(kept_rows, args.plot, f"{t.metadata['ship']['name']}: waves {args.waves}, drift {drift:g} deg")
        out.write(f"wrote {args.plot}\n")
    return 0


def _add_ship_options(p, tables_command: bool = False):
    p.add_argument("--ship", default="s175", help="built-in ship name (s175) or a ship file (TOML; docs/theory/hull.md)")
    p.add_argument("--fn", default="0.15", help="Froude number U/sqrt(g Lpp) (default 0.15; hydro tables: a list)")
    p.add_argument("--heading", default="0,90", help="wave directions chi [deg]: 0 head, 90 beam, 180 following")
    p.add_argument("--kg", type=_number("--kg", lo=0, lo_open=True), help="override KG [m above base]")
    p.add_argument("--gm", type=_number("--gm", lo=0, lo_open=True), help="override GM_T [m]")
    p.add_argument("--kxx", type=_number("--kxx", lo=0, lo_open=True),
                   help="override the roll radius of gyration [m] (instead of the roll period)")
    p.add_argument("--kyy", type=_number("--kyy", lo=0, lo_open=True), help="override the pitch radius of gyration [m]")
    p.add_argument("--roll-damping", choices=["ikeda", "critical", "none"], default="ikeda",
                   help="viscous roll damping: Ikeda's method (default), a fraction of critical, or none")
    p.add_argument("--roll-amplitude", type=_number("--roll-amplitude", lo=0, hi=45, lo_open=True), default=5.0,
                   help="roll amplitude [deg] of the equivalent linearisation (Ikeda; default 5)")
    p.add_argument("--roll-damping-fraction", type=_number("--roll-damping-fraction", lo=0, hi=1), default=0.05,
                   help="fraction of critical (default 0.05)")
    p.add_argument("--workers", type=_number("--workers", lo=1, hi=256, integer=True), default=None, help="worker processes for the 2D solves (default: all cores)")
    p.add_argument("--drift", default=None, help=(
        "drift angles beta0 [deg], the paper's sign (V0 = -U beta0, beta0 < 0 drifts to starboard): e.g. 5,0,-5,-10, "
        "within +-20 deg; the largest |beta0| sets the table's drift range" if tables_command else
        "drift angles beta0 [deg], the paper's sign (V0 = -U beta0, beta0 < 0 drifts to starboard): e.g. 5,0,-5,-10; "
        "within +-20 deg, with --tables within the table's drift range; adds a drift_deg column"))
    if not tables_command:  # hydro rao, hydro coefficients: printed results, optionally read from a table
        p.add_argument("--csv", action="store_true", help="print CSV (the default output)")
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
    s.add_argument("--radius", type=_number("--radius", lo=0, hi=1e4, lo_open=True), help="semicircle radius [m] (default 1)")
    s.add_argument("--beam", type=_number("--beam", lo=0, hi=1e4, lo_open=True), help="beam B [m] (rectangle, lewis)")
    s.add_argument("--draft", type=_number("--draft", lo=0, hi=1e4, lo_open=True), help="draft T [m] (rectangle, lewis)")
    s.add_argument("--area-coefficient", type=_number("--area-coefficient", lo=0, hi=1, lo_open=True),
                   help="sectional area coefficient (lewis)")
    s.add_argument("--contour", help="CSV file of y,z points (z down): keel->waterline half contour or full contour")
    s.add_argument("--kr", default="0.1:3.0:0.1", help="K b values: 'a,b,c' or 'start:stop:step' (default 0.1:3.0:0.1)")
    s.add_argument("--panels", type=_number("--panels", lo=4, hi=limits.MAX_PANELS, integer=True), default=40, help="number of panels on the whole contour (default 40)")
    s.add_argument("--lid", type=_number("--lid", lo=0, hi=limits.MAX_LID_POINTS, integer=True), default=None, help="interior free-surface points for irregular-frequency removal "
                                                       "(default max(6, panels/5); 0 disables the removal)")
    s.add_argument("--roll-centre-z", type=_number("--roll-centre-z"), default=0.0, help="roll axis depth below the waterline [m] (default 0)")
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
    mm.add_argument("--max-order", type=_number("--max-order", lo=1, hi=limits.MAX_MEMORY_ORDER, integer=True),
                    default=20, help="largest order per coupling (default 20)")
    mm.set_defaults(func=cmd_memory)

    sm = sub.add_parser("simulate", help="time-domain simulation from a table file", description=cmd_simulate.__doc__)
    sm.add_argument("--tables", required=True, help="table file from hydro tables")
    sm.add_argument("--duration", type=float, default=600.0, help="simulated time [s] (default 600)")
    sm.add_argument("--dt", type=float, default=0.05, help="time step [s] (default 0.05)")
    sm.add_argument("--waves", default="jonswap:hs=3,tp=10,dir=90",
                    help="none | regular:amp=,period=,dir= | jonswap:hs=,tp=,dir=[,gamma=,s=,n=] | pm:hs=,tp=,dir= "
                         "(dir relative to the ship: 0 head, 90 from port), each with [,ramp=SECONDS] (switch-on, "
                         "default 30)")
    sm.add_argument("--drift", dest="drift_angle", type=float, default=0.0, help="drift angle beta0 [deg]")
    sm.add_argument("--heading", dest="heading_deg", type=float, default=0.0, help="heading [deg from north]")
    sm.add_argument("--seed", type=int, default=1, help="random seed of the irregular sea (default 1)")
    sm.add_argument("--out", help="CSV output file (default: standard output)")
    sm.add_argument("--plot", metavar="FILE.png", help="plot the time series")
    sm.set_defaults(func=cmd_simulate)

    mv = sub.add_parser("manoeuvre", help="turning circle or zig-zag of the manoeuvring model (calm water or waves)",
                        description=cmd_manoeuvre.__doc__)
    mv.add_argument("--ship", default="s175", help="built-in ship or ship file naming its manoeuvring model (default s175)")
    mv.add_argument("--turning-circle", type=float, metavar="DEG", help="turning circle with this rudder angle [deg, + starboard]")
    mv.add_argument("--zigzag", metavar="DEG/DEG", help="zig-zag rudder/heading change [deg], e.g. 10/10")
    mv.add_argument("--rpm", type=float, help="shaft speed [rpm] (default 80 in calm water; with --tables the "
                                              "straight run at the table's middle speed)")
    mv.add_argument("--duration", type=float, help="duration [s] (default 1200 turning circle, 600 zig-zag)")
    mv.add_argument("--dt", type=float, default=0.1, help="time step [s] (default 0.1)")
    mv.add_argument("--heading", type=float, default=0.0, help="initial heading [deg from north]")
    mv.add_argument("--tables", help="seakeeping table file (several Froude numbers) for a run in waves")
    mv.add_argument("--waves", help="as hydro simulate --waves (dir relative to the initial heading); needs --tables")
    mv.add_argument("--seed", type=int, default=1, help="random seed of the irregular sea (default 1)")
    mv.add_argument("--out", required=True, help="CSV output file")
    mv.add_argument("--plot", metavar="FILE.png", help="plot the track and time histories")
    mv.set_defaults(func=cmd_manoeuvre)

    t = sub.add_parser("tables", help="precompute A, B, C, F, RAOs over (Fn, chi, omega) with drift",
                       description=cmd_tables.__doc__)
    _add_ship_options(t, tables_command=True)
    t.set_defaults(drift="5,0,-5,-10", heading="0:180:15")
    t.add_argument("--wavelength-ratio", default="0.3:3.0:0.0692307692", help="lambda/L values (default 40 in 0.3-3.0)")
    t.add_argument("--out", required=True, help="output .npz file")
    t.set_defaults(func=cmd_tables)

    ex = sub.add_parser("export", help="write a table file as NetCDF (Capytaine), BEMIO HDF5 or WAMIT .1/.3/.3fk/.3sc",
                        description=cmd_export.__doc__)
    ex.add_argument("--tables", required=True, help="table file from hydro tables")
    ex.add_argument("--format", required=True, help="netcdf | bemio | wamit")
    ex.add_argument("--out", required=True, help="output file (wamit: the stem of <stem>.1, .3, .3fk, .3sc)")
    ex.add_argument("--drift", type=float, default=0.0, help="drift angle beta0 [deg] of the coefficients (default 0)")
    ex.add_argument("--fn-index", type=int, default=0, help="which Froude number of the table (default 0)")
    ex.add_argument("--ulen", type=float, default=None, help="WAMIT's length scale ULEN [m] (default 1)")
    ex.set_defaults(func=cmd_export)

    bt = sub.add_parser("batch", help="Monte-Carlo batch of time-domain runs on Dask (local cluster or --scheduler)",
                        description=cmd_batch.__doc__)
    bt.add_argument("--tables", required=True, help="table file from hydro tables")
    bt.add_argument("--hs", type=float, required=True, help="significant wave height [m]")
    bt.add_argument("--tp", type=float, required=True, help="peak period [s] (JONSWAP)")
    bt.add_argument("--direction", default="0", help="compass directions the waves come from [deg] (list)")
    bt.add_argument("--spreading", type=float, default=0.0, help="cos-2s spreading exponent (0: long-crested)")
    bt.add_argument("--n-frequencies", type=int, default=100, help="wave frequencies per run (default 100)")
    bt.add_argument("--drift", dest="drift_angles", default="0", help="drift angles beta0 [deg] (list)")
    bt.add_argument("--heading", dest="heading_deg", type=float, default=0.0, help="heading [deg from north]")
    bt.add_argument("--seeds", default="1:10:1", help="random seeds, 'a,b' or 'start:stop:step' (default 1..10)")
    bt.add_argument("--duration", type=float, default=3600.0, help="simulated seconds after the ramp (default 3600)")
    bt.add_argument("--dt", type=float, default=0.05, help="time step [s] (default 0.05)")
    bt.add_argument("--ramp", type=float, default=30.0, help="ramp-up of the sea [s], left out of the statistics")
    bt.add_argument("--scheduler", default=None, help="Dask scheduler address (default: a local cluster)")
    bt.add_argument("--workers", type=int, default=None, help="local cluster workers (default: all cores)")
    bt.add_argument("--serial", action="store_true", help="run in this process (no cluster)")
    bt.add_argument("--out", help="CSV output file (default: standard output)")
    bt.set_defaults(func=cmd_batch)

    f = sub.add_parser("figures", help="regenerate the paper's figures (PNG + CSV)", description=cmd_figures.__doc__)
    f.add_argument("--out", default="out/figures", help="output directory (default out/figures)")
    f.add_argument("--only", default=None, help="comma-separated figure numbers (default: all available)")
    f.add_argument("--roll-damping", choices=["ikeda", "critical", "none"], default="ikeda",
                   help="viscous roll damping of the S-175 figures (default ikeda)")
    _add_encounter_option(f)
    f.set_defaults(func=cmd_figures)

    # sub-commands of the layers above the core (the FMU adapter, the demo), registered through the
    # "hydro.commands" entry points so that hydro never imports them
    for register in _plugin_commands():
        register(sub)
    return p


def _plugin_commands():
    """The register(subparsers) functions of the installed "hydro.commands" entry points, in name order."""
    from importlib.metadata import entry_points

    found = []
    for ep in sorted(entry_points(group="hydro.commands"), key=lambda e: e.name):
        try:
            found.append(ep.load())
        except Exception as exc:  # a broken optional layer must not take the core commands with it
            print(f"hydro: warning: sub-command {ep.name!r} unavailable ({ep.value}: {exc})", file=sys.stderr)
    return found

def cmd_batch(args, out=None):
    """Monte-Carlo batch of irregular-sea time-domain runs on Dask distributed (hydro.batch): one run per
    (direction, drift, seed); a CSV row per run with the standard deviation and the largest |value| of each motion
    and of the wave elevation after the ramp. A local cluster unless --scheduler is given; --serial runs here."""
    from hydro.batch import MonteCarloCase, run_batch
    from hydro.constants import MODES
    from hydro.timedomain.simulation import IrregularSeaSpec

    out = out or sys.stdout
    dirs = parse_float_list(args.direction, "--direction")
    drifts = parse_float_list(args.drift_angles, "--drift")
    seeds = parse_float_list(args.seeds, "--seeds")
    if np.any(seeds < 0) or np.any(seeds != np.round(seeds)):
        raise CliError("--seeds: non-negative integers expected")
    if args.workers is not None and args.workers < 1:
        raise CliError(f"--workers must be at least 1, got {args.workers}")
    cases = [MonteCarloCase(IrregularSeaSpec(hs=args.hs, tp=args.tp, direction_deg=float(d), seed=int(s),
                                             spreading_s=args.spreading, n_frequencies=args.n_frequencies),
                            heading_deg=args.heading_deg, beta0_deg=float(b))
             for d in dirs for b in drifts for s in seeds]
    res = run_batch(args.tables, cases, duration=args.duration, dt=args.dt, ramp_s=args.ramp,
                    address=args.scheduler, n_workers=args.workers, serial=args.serial)
    cols = ["direction_deg", "drift_deg", "seed"] + [f"{k}_{m}" for k in ("std", "max") for m in MODES] + [
        "elevation_std", "elevation_max"]
    rows = [[r["case"]["sea"]["direction_deg"], r["case"]["beta0_deg"], r["case"]["sea"]["seed"], *r["std"], *r["max_abs"],
             r["elevation_std"], r["elevation_max_abs"]] for r in res]
    if args.out:
        atomic_write_csv(args.out, cols, rows)
        out.write(f"wrote {args.out} ({len(rows)} runs)\n")
    else:
        write_csv(rows, cols, out)
    return 0


#: options whose value is a list that may start with a negative number ("--drift -10,0")
_LIST_OPTIONS = ("--drift", "--heading", "--kr", "--wavelength-ratio", "--nu-l", "--fn", "--direction", "--seeds",
                 "--only")


def _join_negative_lists(argv):
    """'--drift -10,0' -> '--drift=-10,0': argparse takes a value starting with '-' for an option unless it is a
    plain negative number."""
    out, i = [], 0
    while i < len(argv):
        a = argv[i]
        if a in _LIST_OPTIONS and i + 1 < len(argv) and re.fullmatch(r"-[0-9.][0-9.,:eE+-]*", argv[i + 1]):
            out.append(f"{a}={argv[i + 1]}")
            i += 2
            continue
        out.append(a)
        i += 1
    return out


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(_join_negative_lists(list(sys.argv[1:] if argv is None else argv)))
    except SystemExit as exc:  # argparse already printed its message (usage errors exit with 2, --help with 0)
        return int(exc.code or 0)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        if hasattr(args, "panels") and args.panels < 4:
            raise CliError(f"--panels must be at least 4, got {args.panels}")
        check_output_paths(args)
        return args.func(args)
    except (CliError, GeometryError, ValueError, OSError) as exc:  # TableError, CoefficientError, BudgetError are ValueErrors
        print(f"hydro: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hydro: interrupted (an output being streamed keeps the rows written so far)", file=sys.stderr)
        return 130
    except MemoryError:  # a last resort: the budgets of hydro.limits should refuse such a request first
        print("hydro: error: out of memory (the request exceeds this machine; see hydro.limits)", file=sys.stderr)
        return 2
    except BrokenPipeError:  # pragma: no cover
        return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())

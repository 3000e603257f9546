"""The main job, stage by stage (each prints a progress line with its time)."""

from __future__ import annotations

import math
import os
import sys
import time

import numpy as np

__all__ = ["main_job"]


#: the headings of the demo's tables: 0 (head seas) to 180 deg (following) in steps of 15 deg
HEADINGS = np.arange(0.0, 180.0001, 15.0)


def _wave_frequencies(ship, n: int, lam_min: float = 0.2, lam_max: float = 3.0) -> np.ndarray:
    """n wave frequencies [rad/s] of wavelengths lam_min..lam_max ship lengths (deep water), increasing."""
    lam = np.linspace(lam_min, lam_max, n)
    return np.sort(np.sqrt(2 * math.pi * ship.g / (lam * ship.lpp)))


class _Stages:
    """Progress lines: '[k/n] what ... (s)' as each stage starts and ends."""

    def __init__(self, stream, n):
        self.stream, self.n, self.k, self.t0 = stream, n, 0, time.perf_counter()

    def start(self, what):
        self.k += 1
        self._t = time.perf_counter()
        self.stream.write(f"[{self.k}/{self.n}] {what} ...\n")
        self.stream.flush()

    def done(self):
        now = time.perf_counter()
        self.stream.write(f"[{self.k}/{self.n}] done in {now - self._t:.1f} s (total {now - self.t0:.1f} s)\n")
        self.stream.flush()


def main_job(out_dir: str = "out", panels: int = 40, roll_damping: str = "ikeda", stream=None) -> dict:
    """The main job (grows with the project): the semicircle verification table and plot against Ursell's
    solution, the paper's Figs. 2-3 (semicircle with lateral drift), the S-175 RAOs at Fn = 0.15 in head and
    beam waves (CSV and plot), the S-175 drift table (.npz), the paper's Figs. 6-15, a 10-minute irregular
    beam-sea simulation of the S-175 drifting at beta0 = -5 deg (time-domain model, CSV and plot), the same run
    through the FMU in fmpy (CSV and plot) and through the ROS 2 node faster than real time (MCAP log), and the log
    read back and replayed. Returns the paths and figures of each stage."""
    from hydro.figures import figures_2d, figures_ship
    from hydro.io_utils import atomic_write_csv
    from hydro.section.geometry import semicircle
    from hydro.section.report import BASE_COLUMNS, plot_section, section_table, ursell_reference
    from hydro.ship import load_ship
    from hydro.strip.report import plot_rao, rao_columns, rao_table
    from hydro.strip.seakeeping import Seakeeping
    from hydro.tables import build_tables, save_tables

    out = stream or sys.stdout
    if panels < 4:
        raise ValueError(f"--panels must be at least 4, got {panels}")
    os.makedirs(out_dir, exist_ok=True)
    st = _Stages(out, 11)
    result = {}

    st.start("semicircle against Ursell's multipole solution, the paper's Figs. 2-3")
    kr = np.round(np.arange(0.05, 5.0001, 0.05), 10)
    rows = section_table(semicircle(1.0), kr, n_panels=panels)
    csv_path = os.path.join(out_dir, "semicircle_coefficients.csv")
    png_path = os.path.join(out_dir, "semicircle_coefficients.png")
    atomic_write_csv(csv_path, BASE_COLUMNS, rows)
    ref = ursell_reference(kr)
    plot_section(rows, png_path, f"Half-immersed circular cylinder, {panels} panels, irregular frequencies removed",
                 ref)
    out.write(f"wrote {csv_path}\nwrote {png_path}\n")
    for path in figures_2d(os.path.join(out_dir, "figures"), which=(2, 3)):
        out.write(f"wrote {path}\n")
    if ref is not None:
        out.write("max relative deviation from Ursell's multipole solution (KR 0.05-3.0 | 3.0-5.0):\n")
        lo = kr <= 3.0 + 1e-9
        for name, col in (("a_sway", 2), ("b_sway", 3), ("a_heave", 4), ("b_heave", 5)):
            dev = np.abs(rows[:, col] / ref[name] - 1)
            out.write(f"  {name:8s} {100 * dev[lo].max():6.3f} % | {100 * dev[~lo].max():6.3f} %\n")
    st.done()

    st.start("S-175 RAOs at Fn 0.15, zero drift, head and beam waves")
    sk = Seakeeping(load_ship("s175"), 0.15, roll_damping=roll_damping)
    rao_rows = rao_table(sk, [0.0, 90.0], np.round(np.arange(0.3, 3.0001, 0.05), 10))  # roll peak at 2.64
    rao_csv = os.path.join(out_dir, "s175_rao_fn015.csv")
    rao_png = os.path.join(out_dir, "s175_rao_fn015.png")
    atomic_write_csv(rao_csv, rao_columns(), rao_rows)
    plot_rao(rao_rows, rao_png, f"S-175, Fn = 0.15, zero drift (roll damping: {roll_damping})")
    out.write(f"wrote {rao_csv}\nwrote {rao_png}\n")
    st.done()

    st.start("S-175 drift table (40 lambda/L x 13 headings x 4 drift angles) and the paper's Figs. 6-15")
    # lambda/L down to 0.2: the time-domain demo sea keeps ~98 % of its energy
    tab = build_tables(sk.ship, [0.15], _wave_frequencies(sk.ship, 40), HEADINGS, roll_damping=roll_damping)
    tab_path = os.path.join(out_dir, "s175_fn015.npz")
    save_tables(tab, tab_path)
    out.write(f"wrote {tab_path}\n")
    for path in figures_ship(os.path.join(out_dir, "figures"), roll_damping=roll_damping):
        out.write(f"wrote {path}\n")
    result["tables"] = tab_path
    st.done()

    st.start("10-minute irregular beam-sea simulation drifting at beta0 = -5 deg (time-domain model)")
    result["simulation"] = _simulation(tab_path, out_dir, out)
    st.done()

    st.start("the same sea state through the FMU in fmpy")
    from fmu.demo import run_demo as fmu_demo

    fs = fmu_demo(tab_path, out_dir)
    for key in ("fmu", "csv", "png"):
        out.write(f"wrote {fs[key]}\n")
    out.write(f"FMU via fmpy: {fs['real_time_factor']:.0f}x real time, largest difference from the native model "
              f"{fs['max_rel_diff_vs_native']:.1e} (relative); heave std {fs['heave_std_m']:.3f} m, roll std "
              f"{fs['roll_std_deg']:.2f} deg\n")
    result["fmu"] = fs
    st.done()

    st.start("the same sea state through the ROS 2 node, faster than real time, logged to MCAP")
    from ros2_node.node import run_demo as node_demo
    from ros2_node.replay import read_log, replay

    mcap_path = os.path.join(out_dir, "s175_node_run.mcap")
    ns = node_demo(tab_path, mcap_path, duration_s=600.0, mcap_overwrite=True)  # the demo's own earlier output
    out.write(f"wrote {ns['mcap_path']} ({ns['messages']} messages, node {ns['realtime_factor']:.0f}x real time)\n")
    result["node"] = ns
    st.done()

    st.start("the MCAP log read back and replayed at 100x")
    log = read_log(ns["mcap_path"])
    bad = [m for m in log.messages if m.decoded is None]
    out.write(f"read back {len(log.messages)} messages on {len(log.topics)} topics "
              f"({', '.join(f'{k} {v}' for k, v in sorted(log.counts.items()))}); undecodable: {len(bad)}\n")
    rs = replay(ns["mcap_path"], rate=100.0, log=log)  # the log just read: replay publishes its raw CDR bytes
    out.write(f"replayed {rs['messages']} messages at 100x: logged span {rs['log_span_s']:.1f} s, replayed in "
              f"{rs['replay_span_s']:.2f} s\n")
    st.done()

    st.start("manoeuvring model (Son & Nomoto, S-175 loading): 10 deg turning circle and 10/10 zig-zag, calm water")
    result["manoeuvres_calm"] = _manoeuvres_calm(out_dir, out)
    st.done()

    st.start("five-speed table for the steered ship (Fn 0.10-0.21, 16 lambda/L in 0.35-3 x 13 headings x 4 drift angles)")
    ms_path = os.path.join(out_dir, "s175_five_speeds.npz")
    # lambda/L from 0.35: at Fn 0.21 shorter following waves would be met almost at rest (omega_e -> 0)
    save_tables(build_tables(sk.ship, list(FIVE_SPEEDS), _wave_frequencies(sk.ship, 16, lam_min=0.35), HEADINGS,
                             roll_damping=roll_damping), ms_path)
    out.write(f"wrote {ms_path}\n")
    result["five_speed_tables"] = ms_path
    st.done()

    st.start("the steered ship in the demo sea: 10 deg turning circle and 10/10 zig-zag with the wave-frequency motion")
    result["manoeuvres_waves"] = _manoeuvres_waves(ms_path, out_dir, out)
    st.done()

    st.start("the example heading autopilot steering the ship node through a 0 -> 30 deg course change in the "
             "drifting beam sea (ROS 2, faster than real time, MCAP log)")
    from ros2_node.autopilot import run_autopilot_demo

    # 600 s at 10 Hz (the autopilot acts at 5 Hz): the course change at 250 s, each held course judged after 150 s
    ap = run_autopilot_demo(ms_path, os.path.join(out_dir, "s175_autopilot_run.mcap"), duration_s=600.0,
                            change_at_s=250.0, settle_s=150.0, rate_hz=10.0, mcap_overwrite=True)
    e0, e1, ch, rud = ap["heading_error_before"], ap["heading_error_after"], ap["course_change"], ap["rudder"]
    out.write(f"wrote {ap['mcap_path']} ({ap['ticks']} ticks, {ap['realtime_factor']:.0f}x real time)\n"
              f"  heading error on course {ch['from_deg']:g} deg: mean {e0['mean_deg']:+.2f}, std {e0['std_deg']:.2f}, "
              f"max {e0['max_abs_deg']:.2f} deg; on {ch['to_deg']:g} deg: mean {e1['mean_deg']:+.2f}, std "
              f"{e1['std_deg']:.2f}, max {e1['max_abs_deg']:.2f} deg\n"
              f"  course change: within 1 deg after {ch['time_to_1deg_s']:.0f} s, overshoot {ch['overshoot_deg']:.2f} "
              f"deg; rudder std {rud['std_deg']:.2f} deg, {rud['sign_changes_per_min']:.1f} sign changes per minute\n")
    result["autopilot"] = {k: v for k, v in ap.items() if k not in ("time", "heading", "rudder_angle")}
    st.done()

    beam = rao_rows[rao_rows[:, 0] == 90.0]
    head = rao_rows[rao_rows[:, 0] == 0.0]
    cols = rao_columns()
    out.write(f"S-175 Fn 0.15: head-sea heave peak {head[:, cols.index('heave_amp')].max():.3f} at lambda/L "
              f"{head[np.argmax(head[:, cols.index('heave_amp')]), 1]:.2f}; pitch max "
              f"{head[:, cols.index('pitch_amp')].max():.3f}; beam-sea roll max "
              f"{beam[:, cols.index('roll_amp')].max():.3f} (|xi4|/(ha nu)) at lambda/L "
              f"{beam[np.argmax(beam[:, cols.index('roll_amp')]), 1]:.2f}\n")
    return result


#: the demo sea state: JONSWAP Hs 3 m, Tp 10 s, beam seas from port (chi = 90 deg) at heading 0, drift -5 deg
DEMO_SEA = dict(hs=3.0, tp=10.0, chi_deg=90.0, heading_deg=0.0, beta0_deg=-5.0, duration=600.0, dt=0.05, seed=1,
                ramp_s=30.0)


def _simulation(tab_path, out_dir, out):
    from hydro.io_utils import StreamingCsv
    from hydro.timedomain.simulation import (RUN_COLUMNS, IrregularSeaSpec, ShipSimulation, iter_run, plot_run,
                                             relative_wave_direction)

    d = DEMO_SEA
    sim = ShipSimulation.from_file(tab_path, dt=d["dt"], heading_deg=d["heading_deg"], beta0_deg=d["beta0_deg"])
    sim.set_waves(IrregularSeaSpec(hs=d["hs"], tp=d["tp"], seed=d["seed"],
                                   direction_deg=relative_wave_direction(d["heading_deg"], d["chi_deg"])),
                  ramp_s=d["ramp_s"])
    csv_path = os.path.join(out_dir, "s175_simulation.csv")
    png_path = os.path.join(out_dir, "s175_simulation.png")
    rows = []
    with StreamingCsv(csv_path, RUN_COLUMNS) as w:
        for row in iter_run(sim, d["duration"], d["dt"]):
            w.write(row)
            rows.append(row)
    plot_run(rows, png_path, f"{sim.tables.metadata['ship']['name']}: JONSWAP Hs {d['hs']:g} m, Tp {d['tp']:g} s, "
                             f"chi {d['chi_deg']:g} deg, drift {d['beta0_deg']:g} deg")
    out.write(f"wrote {csv_path} ({len(rows) - 1} steps of {d['dt']:g} s)\nwrote {png_path}\n")
    return {"csv": csv_path, "png": png_path}


#: the Froude numbers of the steered ship's table: the speed loss of a hard turn (Fn 0.10) to beyond the service
#: speed (the straight run at 80 rpm: Fn 0.202)
FIVE_SPEEDS = (0.10, 0.1275, 0.155, 0.1825, 0.21)


def _write_manoeuvre(res, stem, out_dir, out, columns=None, rows=None):
    from hydro.io_utils import atomic_write_csv
    from hydro.manoeuvring import plot_manoeuvre

    csv_path = os.path.join(out_dir, stem + ".csv")
    png_path = os.path.join(out_dir, stem + ".png")
    atomic_write_csv(csv_path, columns or list(res.columns), rows if rows is not None else res.to_rows(),
                     full_precision=True)
    plot_manoeuvre(res, png_path)
    figs = res.figures()
    out.write(f"wrote {csv_path}\nwrote {png_path}\n")
    keys = ("advance_m", "transfer_m", "tactical_diameter_m", "steady_turning_diameter_m", "steady_speed_m_s",
            "steady_beta0_deg", "steady_heel_deg", "first_overshoot_deg", "second_overshoot_deg")
    out.write("  " + ", ".join(f"{k} {figs[k]:.4g}" for k in keys if k in figs) + "\n")
    return {"csv": csv_path, "png": png_path, "figures": figs}


def _manoeuvres_calm(out_dir, out):
    from hydro.manoeuvring import load_coefficients, loading_from_ship, turning_circle, zigzag
    from hydro.ship import load_ship

    ship = load_ship("s175")
    coeffs = loading_from_ship(load_coefficients(ship.manoeuvring["coefficients"]), ship)
    return {"turning_circle": _write_manoeuvre(turning_circle(coeffs, 10.0, 80.0, dt=0.1, duration=1200.0),
                                               "s175_turning_circle_calm", out_dir, out),
            "zigzag": _write_manoeuvre(zigzag(coeffs, 10.0, 10.0, 80.0, dt=0.1, duration=600.0),
                                       "s175_zigzag_calm", out_dir, out)}


def _manoeuvres_waves(tables_path, out_dir, out):
    from hydro.coupled import WAVE_COLUMNS, SteeredShipSimulation, steered_manoeuvre
    from hydro.timedomain.simulation import IrregularSeaSpec, relative_wave_direction

    d = DEMO_SEA
    result = {}
    for kind, stem, duration in (("turning_circle", "s175_turning_circle_waves", 1200.0),
                                 ("zigzag", "s175_zigzag_waves", 600.0)):
        sim = SteeredShipSimulation.from_file(tables_path, dt=0.1, heading_deg=0.0, rpm=80.0)
        sim.set_waves(IrregularSeaSpec(hs=d["hs"], tp=d["tp"], seed=d["seed"],
                                       direction_deg=relative_wave_direction(0.0, d["chi_deg"])), ramp_s=d["ramp_s"])
        sim.advance_to(d["ramp_s"] + 60.0)
        res = steered_manoeuvre(sim, kind, 10.0, 10.0, duration)
        rows = [r + tuple(map(float, w)) for r, w in zip(res.to_rows(), res.params["wave_rows"])]
        result[kind] = _write_manoeuvre(res, stem, out_dir, out, list(res.columns) + list(WAVE_COLUMNS), rows)
        for w in sim.warnings:
            out.write(f"  note: {w}\n")
    return result

"""The demo's FMU part: build the ShipMotions FMU from the S-175 table, run it with fmpy for the demo sea state
(irregular beam sea from port, JONSWAP Hs 3 m, Tp 10 s, waves from compass 270 deg for heading 0, drift -5 deg, 600 s,
communication step 0.05 s), check it against the native model, write a CSV and a plot.

    from fmu.demo import run_demo
    stats = run_demo("out/s175_fn015.npz", "out")
"""

from __future__ import annotations

import math
import os
import time

import numpy as np

__all__ = ["run_demo", "DEMO"]

OUTPUTS = ["north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r", "wave_elevation"]
DEMO = dict(heading_deg=0.0, drift_deg=-5.0, hs=3.0, tp=10.0, direction_deg=270.0, duration=600.0, step=0.05)


#: the panels of the demo's plot: (output, scale, unit)
PANELS = (("wave_elevation", 1.0, "m"), ("down", 1.0, "m"), ("v", 1.0, "m/s"), ("roll", 180.0 / math.pi, "deg"),
          ("pitch", 180.0 / math.pi, "deg"), ("yaw", 180.0 / math.pi, "deg"))


def _native(tables_path, n_steps, step):
    from hydro.timedomain.simulation import IrregularSeaSpec, ShipSimulation, load_model_data, run

    data = load_model_data(tables_path)  # the fit the FMU's build made (cached per table content): no second fit
    sim = ShipSimulation(data.tables, data.memory, dt=0.05, heading_deg=DEMO["heading_deg"])
    sim.set_heading(DEMO["heading_deg"])
    sim.set_drift(DEMO["drift_deg"])
    sim.set_waves(IrregularSeaSpec(hs=DEMO["hs"], tp=DEMO["tp"], direction_deg=DEMO["direction_deg"]), ramp_s=30.0)
    return run(sim, n_steps * step, step, columns=OUTPUTS)


def run_demo(tables_path, out_dir, fmu_name: str = "ShipMotions.fmu", prefix: str = "s175_fmu") -> dict:
    """Build out_dir/ShipMotions.fmu from tables_path, simulate the demo sea state with fmpy.simulate_fmu, write
    out_dir/<prefix>_simulation.csv and .png (atomically) and return the statistics (paths, times, real-time
    factor, standard deviations, the largest relative difference from the native model)."""
    from fmpy import simulate_fmu

    from hydro.io_utils import atomic_write_csv
    from hydro.timedomain.simulation import plot_run

    from .build import build_fmu

    os.makedirs(out_dir, exist_ok=True)
    t0 = time.perf_counter()
    fmu_path = build_fmu(tables_path, os.path.join(out_dir, fmu_name))
    t_build = time.perf_counter() - t0

    start = {"wave_mode": 2, "wave_hs": DEMO["hs"], "wave_tp": DEMO["tp"],
             "wave_direction": math.radians(DEMO["direction_deg"]), "drift_angle": math.radians(DEMO["drift_deg"]),
             "heading": math.radians(DEMO["heading_deg"])}
    t0 = time.perf_counter()
    res = simulate_fmu(fmu_path, stop_time=DEMO["duration"], output_interval=DEMO["step"], start_values=start,
                       output=OUTPUTS)
    t_sim = time.perf_counter() - t0
    t = np.asarray(res["time"])
    rows = np.column_stack([t] + [np.asarray(res[n]) for n in OUTPUTS])
    n_steps = len(t) - 1

    ref = _native(tables_path, n_steps, DEMO["step"])
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-12)
    rel = float((np.abs(rows[:, 1:] - ref).max(axis=0) / scale).max())

    csv_path = os.path.join(out_dir, f"{prefix}_simulation.csv")
    png_path = os.path.join(out_dir, f"{prefix}_simulation.png")
    atomic_write_csv(csv_path, ["time"] + OUTPUTS, rows)

    plot_run(rows, png_path, f"ShipMotions FMU (fmpy, step {DEMO['step']:g} s): JONSWAP Hs {DEMO['hs']:g} m, Tp "
                             f"{DEMO['tp']:g} s from {DEMO['direction_deg']:g} deg, heading {DEMO['heading_deg']:g} deg, "
                             f"drift {DEMO['drift_deg']:g} deg",
             columns=["time"] + OUTPUTS, panels=PANELS, time_column="time")
    deg = 180.0 / math.pi

    steady = t >= 60.0  # after the 30 s ramp and its transient
    stats = {
        "fmu": fmu_path, "csv": csv_path, "png": png_path,
        "build_s": t_build, "simulate_s": t_sim, "steps": n_steps,
        "real_time_factor": DEMO["duration"] / t_sim,
        "max_rel_diff_vs_native": rel,
        "heave_std_m": float(np.std(res["down"][steady])),
        "roll_std_deg": float(np.std(res["roll"][steady]) * deg),
        "pitch_std_deg": float(np.std(res["pitch"][steady]) * deg),
        "roll_max_deg": float(np.abs(res["roll"]).max() * deg),
        "wave_elevation_std_m": float(np.std(res["wave_elevation"][steady])),
        "mean_v_m_s": float(np.mean(res["v"][steady])),
    }
    return stats


if __name__ == "__main__":  # pragma: no cover
    import json
    import sys

    print(json.dumps(run_demo(sys.argv[1] if len(sys.argv) > 1 else "out/s175_fn015.npz",
                              sys.argv[2] if len(sys.argv) > 2 else "out"), indent=2))

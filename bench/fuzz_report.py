"""The robustness table of docs/robustness.md: generated bad inputs at each input surface of the library and the CLI
(tests/fuzz_cases.py, seeded), counted by outcome. Prints a Markdown table and the cases that went wrong.

    PYTHONPATH=$PWD python bench/fuzz_report.py [--cases-per-surface N] [--seed S] [--adapters] [--node]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "tests"))

import fuzz_cases as fc  # noqa: E402


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases-per-surface", type=int, default=100)
    ap.add_argument("--seed", type=int, default=20261216)
    ap.add_argument("--adapters", action="store_true",
                    help="also the simulation API and the FMU (builds a small S-175 table and its FMU: ~1-2 min)")
    ap.add_argument("--node", action="store_true",
                    help="also the ROS 2 node in process (builds a small S-175 table; ROS domain 91: ~1 min)")
    a = ap.parse_args(argv)
    from hydro.ship import load_ship
    from hydro.ship.shipfile import ShipFileError
    from hydro.tables.table import TableError, load_tables

    rng = np.random.default_rng(a.seed)
    n = a.cases_per_surface
    tally = fc.Tally()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        good = os.path.join(tmp, "good.npz")
        np.savez(good, **fc.synthetic_table())
        # table files, through the library and through four sub-commands
        for label, path, needles in fc.table_cases(rng, n, tmp):
            o, d = fc.run_library(lambda: load_tables(path), needles, (TableError,),
                                  check=lambda t: all(np.all(np.isfinite(v)) for k, v in t.arrays.items()
                                                      if k != "metadata"))
            tally.add("table files (load_tables)", label, o, d)
        cmds = [["simulate", "--duration", "1"], ["memory"], ["rao", "--fn", "0.1"], ["coefficients", "--fn", "0.1"]]
    # a mutation the schema accepts (e.g. F_tau negated) would start a memory fit of the synthetic table in
    # simulate/memory (~30 s, valid work, not a hang): those go through rao/coefficients, which read the table only
        for k, (label, path, needles) in enumerate(fc.table_cases(rng, n // 2, tmp)):
            argv = cmds[k % 4] + ["--tables", path]
            if k % 4 < 2 and fc.run_library(lambda: load_tables(path), [], (TableError,))[0] == "accepted":
                argv = cmds[2 + k % 2] + ["--tables", path]
            o, d = fc.run_cli(argv, needles, inputs=[path])
            tally.add("table files (CLI)", label, o, d)
        fifo = os.path.join(tmp, "fifo.npz")
        os.mkfifo(fifo)
        for path in (fifo, "/dev/zero", tmp):
            o, d = fc.run_subprocess(["simulate", "--tables", path, "--duration", "1"], ["not a regular file"])
            tally.add("table files (CLI)", f"special:{path}", o, d)
        # contour files through hydro section
        for k, (label, text, expect_error) in enumerate(fc.contour_cases(rng, n)):
            p = os.path.join(tmp, f"c{k}.csv")
            with open(p, "w") as fh:
                fh.write(text)
            o, d = fc.run_cli(["section", "--contour", p, "--kr", "0.5,1.0"], [p, "contour"], inputs=[p])
            if (expect_error and o == "accepted") or (not expect_error and o == "clear"):
                o = "unclear"
            tally.add("contour files (hydro section)", label, o, d)
        # ship files through load_ship
        offsets = os.path.join(os.path.dirname(fc.__file__), os.pardir, "hydro", "data", "s175_offsets.csv")
        for k, (label, text, key) in enumerate(fc.ship_cases(rng, n, os.path.abspath(offsets))):
            p = os.path.join(tmp, f"s{k}.toml")
            with open(p, "w") as fh:
                fh.write(text)
            o, d = fc.run_library(lambda: load_ship(p), [key, "toml", "[loading]"], (ShipFileError,))
            tally.add("ship files (load_ship)", label, o, d)
        # command-line values and sizes
        sys.path.insert(0, os.path.dirname(fc.__file__))
        from test_fuzz import _cli_cases

        for argv, needles in _cli_cases(rng, good):
            o, d = fc.run_cli(argv, needles, inputs=[good])
            tally.add("CLI values and sizes", " ".join(argv[-2:]), o, d)
        if a.adapters:
            _adapters(rng, n, tally, tmp)
        if a.node:
            _node(rng, n, tally, tmp)
    print(tally.table())
    print(f"\n{sum(sum(c.values()) for c in tally.counts.values())} cases in {time.perf_counter() - t0:.1f} s "
          f"(seed {a.seed})")
    for s, lab, o, d in tally.failures:
        print(f"- {s} | {lab} | {o} | {d}")
    return 1 if tally.failures else 0


def _adapters(rng, n, tally, tmp):
    """The simulation API after its memory fit and the FMU through fmpy (tests/fuzz_adapters.py)."""
    import fuzz_adapters as fa
    from conftest import build_small_table
    from fmpy import extract, read_model_description

    from fmu.build import build_fmu
    from hydro.coupled import SteeredShipSimulation
    from hydro.timedomain.simulation import IrregularSeaSpec, ShipSimulation

    table = build_small_table(os.path.join(tmp, "small.npz"), [0.15])
    sea = IrregularSeaSpec(2.0, 10.0, 270.0, n_frequencies=50)
    for steered, sim in ((False, ShipSimulation.from_file(table, heading_deg=10.0, beta0_deg=-3.0)),
                         (True, SteeredShipSimulation.from_file(table))):
        sim.set_waves(sea, ramp_s=5.0)
        sim.advance_to(2.0)
        for label, call, needles in fa.api_cases(rng, n, steered):
            tally.add(f"simulation API ({type(sim).__name__})", label, *fa.run_api(sim, call, needles))
    fmu = build_fmu(table, os.path.join(tmp, "ShipMotions.fmu"))
    md = read_model_description(fmu)
    host = fa.FmuHost(md, extract(fmu, unzipdir=os.path.join(tmp, "fmu")))
    for mode in (0, 1):
        host.start({"steering_mode": mode}, fa.GOOD_INPUTS)
        host.step()
        for label, name, value in fa.fmu_input_cases(rng, n, md):
            tally.add("FMU inputs (both steering modes)", f"mode {mode}: {label}",
                      *fa.run_fmu_input(host, name, value, saturated=("rudder_command", "propeller_rpm_command")))
        for label, dt, offset, h in fa.fmu_step_cases(rng, n // 4):
            tally.add("FMU step sizes", f"mode {mode}: {label}", *fa.run_fmu_step(host, dt, offset, h, mode))
    for label, name, parameters in fa.fmu_parameter_cases(rng, n // 2, md):
        tally.add("FMU parameters", label, *fa.run_fmu_parameters(host, name, parameters))
    for calls in fa.fmu_sequence_cases(rng, n // 2):
        tally.add("FMU calling sequences", " ".join(calls), *fa.run_fmu_sequence(host, calls, int(rng.integers(2))))
    host.close()


def _node(rng, n, tally, tmp):
    """The ROS 2 node in process, both steering modes (tests/fuzz_node.py)."""
    import rclpy

    import fuzz_node as fnode
    from conftest import build_small_table
    from ros2_node.node import init_context

    table = os.path.join(tmp, "small.npz")
    if not os.path.exists(table):
        build_small_table(table, [0.15])
    ctx = init_context(91)
    try:
        for steered in (False, True):
            host = fnode.NodeHost(ctx, table, os.path.join(tmp, f"node_{steered}.mcap"), steered=steered)
            if steered:
                for label, topic, data, expected in fnode.actuator_cases(rng, n, host.node):
                    tally.add("ROS node ~/cmd_rudder, ~/cmd_propeller_rpm", label,
                              *fnode.run_message(host, topic, data, expected))
            else:
                for label, data, expected in fnode.cmd_velocity_cases(rng, n, host.node):
                    tally.add("ROS node ~/cmd_velocity", label,
                              *fnode.run_message(host, "cmd_velocity", data, expected))
            for label, params, needles in fnode.runtime_parameter_cases(rng, n // 2, steered):
                tally.add("ROS node run-time parameters (both modes)", label,
                          *fnode.run_runtime_parameters(host, params, needles))
            host.close()
        start_dir = os.path.join(tmp, "startup")
        os.makedirs(start_dir)
        for label, over, needles, protected in fnode.startup_cases(rng, n, start_dir, table):
            tally.add("ROS node start-up parameters", label,
                      *fnode.run_startup(ctx, table, start_dir, over, needles, protected))
        host = fnode.ClockHost(ctx, table, os.path.join(tmp, "node_clock.mcap"))
        for label, seq in fnode.clock_cases(rng, n // 2):
            tally.add("ROS node /clock (use_sim_time)", label, *fnode.run_clock(host, seq))
        host.close()
    finally:
        rclpy.shutdown(context=ctx)


if __name__ == "__main__":
    sys.exit(main())

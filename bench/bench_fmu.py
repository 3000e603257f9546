"""Real-time factor of the ShipMotions FMU through fmpy (goal: >= 500x real time at a 0.05 s communication step in
an irregular sea), next to the native model, and where the time goes per step: the model, our slave code, pythonfmu's
C layer, fmpy's host loop.

Irregular long-crested beam sea (JONSWAP Hs 3 m, Tp 10 s from port, 200 components), drift -5 deg, 600 s, 0.05 s.
Rows:
  fmpy.simulate_fmu  - the host loop of fmpy (input, doStep, recorder of the 13 outputs), irregular sea and calm;
  FMU2Slave loop     - doStep + one getReal of the 13 outputs per step from Python through the FMU's binary;
  slave in-process   - the same calls made on the Python slave object (fmu.ship_motions.ShipMotions) directly;
  native advance_to  - ShipSimulation.advance_to every 0.05 s, which returns the outputs (what do_step calls);
  native model.run   - the block run (inputs constant, vectorised).
Per step: our slave code = slave in-process - native advance_to; pythonfmu's C layer = FMU2Slave loop - slave
in-process; fmpy's host loop = simulate_fmu - FMU2Slave loop. The calm rows show the part that does not depend on
the wave excitation.
Run: .venv/bin/python bench/bench_fmu.py [--tables out/s175_fn015.npz] [--duration 600] [--repeat 3] [--clock cpu]
--clock cpu times with the process's CPU time instead of the wall clock: on a loaded shared machine that is the
figure of what the code costs (the wall-clock real-time factor then holds for an unloaded core).
"""

import argparse
import math
import os
import sys
import tempfile
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))

OUTPUTS = ["north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r", "wave_elevation"]


clock = time.perf_counter   # or time.process_time (--clock cpu)


def best(f, repeat):
    walls = []
    for _ in range(repeat):
        t0 = clock()
        f()
        walls.append(clock() - t0)
    return min(walls)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tables", default=os.path.join(os.path.dirname(HERE), "out", "s175_fn015.npz"))
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--step", type=float, default=0.05)
    ap.add_argument("--components", type=int, default=200)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall")
    args = ap.parse_args()
    global clock
    clock = time.process_time if args.clock == "cpu" else time.perf_counter

    from fmpy import extract, read_model_description, simulate_fmu
    from fmpy.fmi2 import FMU2Slave

    from fmu.build import build_fmu
    from hydro.timedomain.simulation import IrregularSeaSpec, ShipSimulation

    tmp = tempfile.mkdtemp(prefix="bench_fmu_")
    t0 = time.perf_counter()
    fmu = build_fmu(args.tables, os.path.join(tmp, "ShipMotions.fmu"))
    print(f"build_fmu: {time.perf_counter() - t0:.1f} s (includes the fluid-memory fit, cached for the runs below)")
    fmu_dir = extract(fmu, unzipdir=os.path.join(tmp, "x"))
    md = read_model_description(fmu_dir)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    n = int(round(args.duration / args.step))
    D = math.radians
    sea = dict(wave_mode=2, wave_hs=3.0, wave_tp=10.0, wave_direction=D(270.0), drift_angle=D(-5.0), heading=0.0)
    calm = dict(sea, wave_mode=0)
    params = dict(n_frequencies=args.components)
    print(f"clock: {args.clock}; {args.duration:g} s at {args.step:g} s ({n} steps), JONSWAP Hs 3 m Tp 10 s from 270 deg, "
          f"{args.components} components, drift -5 deg; best of {args.repeat}")

    rows = []

    def report(name, wall):
        rows.append((name, wall))
        print(f"  {name:<34s} {args.duration / wall:8.0f}x real time  {1e6 * wall / n:7.1f} us/step")

    for label, inputs in (("irregular", sea), ("calm", calm)):
        report(f"fmpy.simulate_fmu, {label}",
               best(lambda: simulate_fmu(fmu_dir, stop_time=args.duration, output_interval=args.step,
                                         start_values=dict(params, **inputs), output=OUTPUTS), args.repeat))

    def slave_loop(inputs):
        s = FMU2Slave(guid=md.guid, unzipDirectory=fmu_dir, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="bench")
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        s.setInteger([vr["n_frequencies"]], [args.components])
        s.enterInitializationMode()
        s.setInteger([vr["wave_mode"]], [inputs["wave_mode"]])
        reals = [k for k in inputs if k != "wave_mode"]
        s.setReal([vr[k] for k in reals], [inputs[k] for k in reals])
        s.exitInitializationMode()
        out_vr = [vr[k] for k in OUTPUTS]
        t0 = clock()
        for k in range(n):
            s.doStep(currentCommunicationPoint=k * args.step, communicationStepSize=args.step)
            s.getReal(out_vr)
        wall = clock() - t0
        s.terminate()
        s.freeInstance()
        return wall

    for label, inputs in (("irregular", sea), ("calm", calm)):
        report(f"FMU2Slave loop, {label}", min(slave_loop(inputs) for _ in range(args.repeat)))

    from fmu.ship_motions import ShipMotions

    def in_process(inputs):
        s = ShipMotions(instance_name="bench", resources=os.path.join(fmu_dir, "resources"))
        s.setup_experiment(0.0)
        s.set_integer([vr["n_frequencies"]], [args.components])
        s.enter_initialization_mode()
        s.set_integer([vr["wave_mode"]], [inputs["wave_mode"]])
        reals = [k for k in inputs if k != "wave_mode"]
        s.set_real([vr[k] for k in reals], [inputs[k] for k in reals])
        s.exit_initialization_mode()
        out_vr = [vr[k] for k in OUTPUTS]
        t0 = clock()
        for k in range(n):
            assert s.do_step(k * args.step, args.step)
            s.get_real(out_vr)
        return clock() - t0

    for label, inputs in (("irregular", sea), ("calm", calm)):
        report(f"slave in-process, {label}", min(in_process(inputs) for _ in range(args.repeat)))

    def native(inputs, block=False):
        sim = ShipSimulation.from_file(args.tables, dt=args.step)
        sim.set_drift(-5.0)
        if inputs["wave_mode"]:
            sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=270.0, n_frequencies=args.components),
                          ramp_s=30.0)
        t0 = clock()
        if block:
            sim.model.run(n)
        else:
            for k in range(1, n + 1):
                sim.advance_to(k * args.step)  # returns the outputs
        return clock() - t0

    for label, inputs in (("irregular", sea), ("calm", calm)):
        report(f"native advance_to, {label}", min(native(inputs) for _ in range(args.repeat)))
    report("native model.run (block), irregular", min(native(sea, block=True) for _ in range(args.repeat)))

    w = dict(rows)
    us = lambda a, b: 1e6 * (w[a] - w[b]) / n  # noqa: E731
    model = {k: 1e6 * w[f"native advance_to, {k}"] / n for k in ("irregular", "calm")}
    ours = {k: us(f"slave in-process, {k}", f"native advance_to, {k}") for k in ("irregular", "calm")}
    c_layer = {k: us(f"FMU2Slave loop, {k}", f"slave in-process, {k}") for k in ("irregular", "calm")}
    host = {k: us(f"fmpy.simulate_fmu, {k}", f"FMU2Slave loop, {k}") for k in ("irregular", "calm")}
    print("per step (differences of best-of times; noisy on a shared machine):")
    for name, part in (("the model (native advance_to)", model), ("our slave code (do_step + get_real)", ours),
                       ("pythonfmu C layer (2 calls)", c_layer), ("fmpy host loop (recorder)", host)):
        print(f"  {name:<38s} {part['irregular']:6.1f} us irregular, {part['calm']:6.1f} us calm")
    rtf = args.duration / w["fmpy.simulate_fmu, irregular"]
    print(f"fmpy real-time factor {rtf:.0f}x (goal >= 500x): {'met' if rtf >= 500 else 'NOT met'}")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()

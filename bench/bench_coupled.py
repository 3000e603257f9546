"""Speed of the steered ship (hydro/coupled.py): manoeuvring model + one seakeeping model per table speed.

    .venv/bin/python bench/bench_coupled.py --tables T.npz [--duration 600] [--dt 0.05] [--parts]

Prints, per step and as a real-time factor: the manoeuvring model alone, the steered ship in calm water and in an
irregular sea (JONSWAP Hs 3 m, Tp 10 s, 200 components, waves from the port beam) during a 10 deg turning circle,
with the number of table speeds (seakeeping models stepped per step), whether the kernels are compiled
(hydro.compiled; HYDRO_JIT=0 runs them interpreted) and the machine's load average. Figures are
printed, never asserted (goal: >= 1000x real time per step)."""

from __future__ import annotations

import argparse
import math
import os
import time


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tables", required=True)
    ap.add_argument("--duration", type=float, default=600.0)
    ap.add_argument("--dt", type=float, default=0.05)
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--parts", action="store_true",
                    help="also where a single step's time goes: in the steady turn (after 400 s), per part of "
                         "advance_to, and the re-discretisations of the turning circle from the straight run")
    args = ap.parse_args()
    from hydro.coupled import SteeredShipSimulation
    from hydro.manoeuvring import ManoeuvringModel
    from hydro.timedomain.simulation import IrregularSeaSpec

    from hydro.compiled import COMPILED

    print(f"load average {os.getloadavg()[0]:.2f} ({os.cpu_count()} cores); kernels "
          f"{'compiled (numba)' if COMPILED else 'interpreted (HYDRO_JIT=0 or no numba)'}")
    t0 = time.perf_counter()
    sim = SteeredShipSimulation.from_file(args.tables, dt=args.dt)
    print(f"set-up (memory fits of {sim.speeds.size} table speeds, cached per table content): "
          f"{time.perf_counter() - t0:.1f} s")
    t0 = time.perf_counter()
    sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=270.0), ramp_s=0.0)
    sim.set_rudder(math.radians(10.0))
    sim.advance_to(10 * args.dt)    # the kernels' first calls: compiled (or loaded from numba's cache) here
    print(f"first steps (kernels compiled or loaded): {time.perf_counter() - t0:.2f} s")
    n = int(round(args.duration / args.dt))

    def run(waves, block=False):
        best = math.inf
        for _ in range(args.repeat):
            sim.reset()
            sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=270.0) if waves else None, ramp_s=30.0)
            sim.set_rudder(math.radians(10.0))
            t = time.perf_counter()
            if block:
                sim.run(args.duration, block_s=1.0)
            else:
                for k in range(1, n + 1):
                    sim.advance_to(k * args.dt)
            best = min(best, time.perf_counter() - t)
        return best

    m = ManoeuvringModel(sim.manoeuvring.coeffs)
    x = sim.manoeuvring.straight_run_state(float(sim.command[1]))
    t = time.perf_counter()
    for _ in range(n):
        x = m.step(x, (math.radians(10.0), float(sim.command[1])), args.dt)
    tm = time.perf_counter() - t
    print(f"manoeuvring model alone: {1e6 * tm / n:8.1f} us/step, {args.duration / tm:8.0f}x real time")
    if args.parts:
        parts(sim, args)
    for label, waves in (("steered ship, calm water", False), ("steered ship, irregular sea", True)):
        w = run(waves)
        print(f"{label} ({sim.speeds.size} seakeeping models), per step: {1e6 * w / n:8.1f} us/step, "
              f"{args.duration / w:8.0f}x real time (goal >= 1000x)")
        w = run(waves, block=True)
        print(f"{label} ({sim.speeds.size} seakeeping models), run() 1-s blocks: {1e6 * w / n:8.1f} us/step, "
              f"{args.duration / w:8.0f}x real time")


def parts(sim, args):
    """The parts of SteeredShipSimulation.advance_to, called one by one as advance_to calls them (best of
    --repeat), in the steady 10-deg turn (after 400 s, no re-discretisation), calm and irregular sea; and the count
    and time of the matrix exponentials (ShipMotionModel._discretise) over the benchmark's turning circle."""
    import hydro.timedomain.model as model_module
    from hydro.timedomain.simulation import IrregularSeaSpec

    pc = time.perf_counter
    n = 2000
    for waves in (False, True):
        best = None
        for _ in range(args.repeat):
            sim.reset()
            sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=270.0) if waves else None, ramp_s=30.0)
            sim.set_rudder(math.radians(10.0))
            sim.advance_to(400.0)
            acc = [0.0] * 4
            for k in range(1, n + 1):
                t0 = pc()
                sim._apply_course()
                t1 = pc()
                sim._step_manoeuvring(args.dt)
                t2 = pc()
                sim._step_seakeeping(400.0 + k * args.dt, args.dt)
                t3 = pc()
                sim.outputs()
                t4 = pc()
                for i, d in enumerate((t1 - t0, t2 - t1, t3 - t2, t4 - t3)):
                    acc[i] += d
            best = acc if best is None or sum(acc) < sum(best) else best
        us = [1e6 * a / n for a in best]
        print(f"  parts of a step in the steady turn ({'irregular sea' if waves else 'calm water'}): course hand-over "
              f"{us[0]:.1f}, manoeuvring step {us[1]:.1f}, seakeeping step of the {sim.speeds.size} speeds "
              f"{us[2]:.1f}, outputs {us[3]:.1f}; sum {sum(us):.1f} us")
    calls = {"n": 0, "t": 0.0}
    original = model_module.ShipMotionModel._discretise

    def counted(self):
        t0 = pc()
        original(self)
        calls["n"] += 1
        calls["t"] += pc() - t0

    model_module.ShipMotionModel._discretise = counted
    try:
        sim.reset()
        sim.set_rudder(math.radians(10.0))
        calls.update(n=0, t=0.0)
        steps = int(round(args.duration / args.dt))
        for k in range(1, steps + 1):
            sim.advance_to(k * args.dt)
    finally:
        model_module.ShipMotionModel._discretise = original
    print(f"  re-discretisations over the {args.duration:g}-s turning circle (calm): {calls['n']}, "
          f"{1e3 * calls['t'] / max(calls['n'], 1):.2f} ms each, {1e6 * calls['t'] / steps:.1f} us per step on average")


if __name__ == "__main__":
    main()

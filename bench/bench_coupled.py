"""Speed of the steered ship (hydro/coupled.py): manoeuvring model + one seakeeping model per table speed.

    .venv/bin/python bench/bench_coupled.py --tables T.npz [--duration 600] [--dt 0.05] [--parts]

Prints, per step and as a real-time factor: the manoeuvring model alone, the steered ship in calm water and in an
irregular sea (JONSWAP Hs 3 m, Tp 10 s, 200 components, waves from the port beam) during a 10 deg turning circle,
with the number of table speeds (seakeeping models stepped per step), whether the kernels are compiled
(hydro.compiled; HYDRO_JIT=0 runs them interpreted) and the machine's load average. Each case is the best of
--repeat runs; before each run 2000 steps of the manoeuvring model alone are timed and printed in [] with the best
one: on a shared host the same code runs up to twice as slowly for seconds at a time, and that figure says how fast
the machine was. Figures are printed, never asserted (goal: >= 1000x real time per step)."""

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
    ap.add_argument("--repeat", type=int, default=5)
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

    m = ManoeuvringModel(sim.manoeuvring.coeffs)
    x0 = sim.manoeuvring.straight_run_state(float(sim.command[1]))

    def yardstick(steps=2000):
        """us per step of the manoeuvring model alone (how fast the machine is right now: on a shared host it
        changes by up to 2x within seconds)."""
        x = x0
        t = time.perf_counter()
        for _ in range(steps):
            x = m.step(x, (math.radians(10.0), float(sim.command[1])), args.dt)
        return 1e6 * (time.perf_counter() - t) / steps

    def run(waves, block=False):
        """The best repeat's wall time and the yardstick measured just before it."""
        best = (math.inf, math.nan)
        for _ in range(args.repeat):
            y = yardstick()
            sim.reset()
            sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=270.0) if waves else None, ramp_s=30.0)
            sim.set_rudder(math.radians(10.0))
            t = time.perf_counter()
            if block:
                sim.run(args.duration, block_s=1.0)
            else:
                for k in range(1, n + 1):
                    sim.advance_to(k * args.dt)
            best = min(best, (time.perf_counter() - t, y))
        return best

    tm = min(yardstick(n) for _ in range(args.repeat)) * 1e-6 * n
    print(f"manoeuvring model alone: {1e6 * tm / n:8.1f} us/step, {args.duration / tm:8.0f}x real time (best of "
          f"{args.repeat}; each repeat below is preceded by 2000 such steps, their us/step in [])")
    if args.parts:
        parts(sim, args)
    for label, waves in (("steered ship, calm water", False), ("steered ship, irregular sea", True)):
        w, y = run(waves)
        print(f"{label} ({sim.speeds.size} seakeeping models), per step: {1e6 * w / n:8.1f} us/step, "
              f"{args.duration / w:8.0f}x real time (goal >= 1000x) [{y:.1f}]")
        w, y = run(waves, block=True)
        print(f"{label} ({sim.speeds.size} seakeeping models), run() 1-s blocks: {1e6 * w / n:8.1f} us/step, "
              f"{args.duration / w:8.0f}x real time [{y:.1f}]")


def parts(sim, args):
    """Where a single step's time goes (best of --repeat), in the steady 10-deg turn (after 400 s: no
    re-discretisation), calm and irregular sea: the whole advance_to, of it the stack's kernel inputs
    (ModelStack.kernel_inputs) and the steered-step kernel (hydro.coupled._steered_step), the rest being the Python
    around them (advance_to's checks, the stack's bookkeeping, the outputs object); and the count and time of the
    matrix exponentials (ShipMotionModel._discretise) and of the chi-cell gathers over the benchmark's turning
    circle from the straight run."""
    import hydro.coupled as coupled
    import hydro.timedomain.model as model_module
    from hydro.timedomain.simulation import IrregularSeaSpec
    from hydro.timedomain.stack import ModelStack

    pc = time.perf_counter
    n = 2000
    acc = {}

    def timed(name, fn):
        def wrapper(*a, **kw):
            t0 = pc()
            r = fn(*a, **kw)
            acc[name] = acc.get(name, 0.0) + pc() - t0
            acc[name + " calls"] = acc.get(name + " calls", 0) + 1
            return r
        return wrapper

    kernel, inputs = coupled._steered_step, ModelStack.kernel_inputs
    for waves in (False, True):
        best = None
        for _ in range(args.repeat):
            sim.reset()
            sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=270.0) if waves else None, ramp_s=30.0)
            sim.set_rudder(math.radians(10.0))
            sim.advance_to(400.0)
            acc.clear()
            coupled._steered_step, ModelStack.kernel_inputs = timed("kernel", kernel), timed("inputs", inputs)
            try:
                t0 = pc()
                for k in range(1, n + 1):
                    sim.advance_to(400.0 + k * args.dt)
                total = pc() - t0
            finally:
                coupled._steered_step, ModelStack.kernel_inputs = kernel, inputs
            res = (total, acc.get("kernel", 0.0), acc.get("inputs", 0.0))
            best = res if best is None or res[0] < best[0] else best
        total, k_, i_ = (1e6 * x / n for x in best)
        print(f"  a step in the steady turn ({'irregular sea' if waves else 'calm water'}): {total:.1f} us = the "
              f"steered-step kernel {k_:.1f} + the kernel inputs {i_:.1f} + the Python around them "
              f"{total - k_ - i_:.1f} us")
    original, gather = model_module.ShipMotionModel._discretise, ModelStack._gather_cells
    for waves in (False, True):
        acc.clear()
        model_module.ShipMotionModel._discretise = timed("discretise", original)
        ModelStack._gather_cells = timed("gather", gather)
        try:
            sim.reset()
            sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=270.0) if waves else None, ramp_s=30.0)
            sim.set_rudder(math.radians(10.0))
            acc.clear()
            steps = int(round(args.duration / args.dt))
            for k in range(1, steps + 1):
                sim.advance_to(k * args.dt)
        finally:
            model_module.ShipMotionModel._discretise, ModelStack._gather_cells = original, gather
        nd, td = acc.get("discretise calls", 0), acc.get("discretise", 0.0)
        ng, tg = acc.get("gather calls", 0), acc.get("gather", 0.0)
        print(f"  over the {args.duration:g}-s turning circle ({'irregular sea' if waves else 'calm water'}): {nd} "
              f"re-discretisations, {1e3 * td / max(nd, 1):.2f} ms each, {1e6 * td / steps:.1f} us per step on "
              f"average; {ng} chi-cell gathers, {1e6 * tg / steps:.1f} us per step")


if __name__ == "__main__":
    main()

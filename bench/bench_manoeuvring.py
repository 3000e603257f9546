"""Cost of the manoeuvring model (hydro.manoeuvring): per-step cost of ManoeuvringModel.step (the checked public call)
and of the unchecked inner step the runners use, per-state cost of the vectorised derivatives, and a 1-hour run
(a 10/10 zig-zag repeated for an hour at 80 rpm), printed as us/step and real-time factor. One core.
Run: PYTHONPATH=. .venv/bin/python bench/bench_manoeuvring.py [--dt 0.1] [--duration 3600]
"""

import argparse
import math
import time

import numpy as np

from hydro.manoeuvring import ManoeuvringModel, load_coefficients, zigzag


def _best(fn, repeat=5):
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        n = fn()
        best = min(best, (time.perf_counter() - t0) / n)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--dt", type=float, default=0.1)
    ap.add_argument("--duration", type=float, default=3600.0)
    args = ap.parse_args()
    model = ManoeuvringModel(load_coefficients())
    x = model.straight_run_state(80.0)
    cmd = np.array([math.radians(5.0), 80.0])

    def public(n=2000):
        s = x
        for _ in range(n):
            s = model.step(s, cmd, args.dt)
        return n

    xs = tuple(float(q) for q in x)
    c = (float(cmd[0]), float(cmd[1]))

    def inner(n=5000):
        s = xs
        for _ in range(n):
            s = model._step_scalar(s, c, args.dt)
        return n

    batch = np.tile(x, (10000, 1))
    batch[:, 1] = np.linspace(-1, 1, 10000)

    def vectorised():
        model.derivatives(batch, cmd)
        return len(batch)

    t_pub, t_in, t_vec = _best(public), _best(inner), _best(vectorised)
    print(f"step (checked, one state):      {t_pub * 1e6:8.1f} us/step  -> real-time factor {args.dt / t_pub:8.0f} "
          f"at dt = {args.dt:g} s")
    print(f"inner RK4 step (runners):       {t_in * 1e6:8.1f} us/step  -> real-time factor {args.dt / t_in:8.0f}")
    print(f"derivatives, 10 000 states:     {t_vec * 1e6:8.3f} us/state")
    t0 = time.perf_counter()
    res = zigzag(model, rudder_deg=10.0, heading_change_deg=10.0, rpm=80.0, dt=args.dt, duration=args.duration)
    wall = time.perf_counter() - t0
    n = len(res.t) - 1
    print(f"{args.duration:g} s zig-zag 10/10 ({n} steps, {len(res.switch_times)} reversals): {wall:.2f} s wall, "
          f"{wall / n * 1e6:.1f} us/step, real-time factor {args.duration / wall:.0f}")


if __name__ == "__main__":
    main()

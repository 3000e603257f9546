"""The compiled per-step kernels (hydro/compiled.py, docs/theory/compiled_kernels.md): each compiled kernel equals
its own interpreted function on the same inputs, and a steered run with the kernels interpreted (HYDRO_JIT=0, a
separate process) equals the compiled run. The physics of the kernels is checked where it is defined
(tests/test_manoeuvring.py: the independent implementation of the published equations; tests/test_coupled.py: the
stacked step against each model stepping by itself)."""

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from hydro import compiled
from hydro.compiled import interpreted
from hydro.manoeuvring import ManoeuvringModel
from hydro.manoeuvring.model import son_nomoto_rates, son_nomoto_rk4
from hydro.timedomain import stack

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_the_kernels_are_compiled_in_the_projects_environment():
    """numba is a dependency: without HYDRO_JIT=0 the kernels are numba dispatchers with a Python original."""
    if os.environ.get("HYDRO_JIT", "1").strip() == "0":
        pytest.skip("HYDRO_JIT=0 is set for this run")
    assert compiled.COMPILED
    for f in (son_nomoto_rates, son_nomoto_rk4, stack._linear_step, stack._wave_forces, stack._rotated_wave_forces):
        assert interpreted(f) is not f and callable(interpreted(f)), f


def _states(model, n, rng):
    """n states over the model's domain: speeds 2-9 m/s, drift to 25 deg, yaw rates to 1.5 deg/s, heel to
    20 deg, rudder to the limit, shaft 20-110 rpm, and commands beyond the actuator limits."""
    lim = model.actuators.rudder_max
    u = rng.uniform(2.0, 9.0, n)
    x = np.column_stack([u, u * np.tan(np.radians(rng.uniform(-25, 25, n))), np.radians(rng.uniform(-1.5, 1.5, n)),
                         rng.uniform(-1e4, 1e4, n), rng.uniform(-1e4, 1e4, n), rng.uniform(-7, 7, n),
                         np.radians(rng.uniform(-3, 3, n)), np.radians(rng.uniform(-20, 20, n)),
                         rng.uniform(-lim, lim, n), rng.uniform(20.0, 110.0, n)])
    c = np.column_stack([rng.uniform(-2 * lim, 2 * lim, n), rng.uniform(0.0, 1.5 * model.actuators.shaft_max_rpm, n)])
    return x, c


def test_the_manoeuvring_kernels_equal_their_interpreted_source():
    model = ManoeuvringModel()
    k = model.kernel_constants
    x, c = _states(model, 300, np.random.default_rng(7))
    rates_c = np.array([son_nomoto_rates(tuple(a), b[0], b[1], k) for a, b in zip(x.tolist(), c.tolist())])
    rates_i = np.array([interpreted(son_nomoto_rates)(tuple(a), b[0], b[1], k) for a, b in zip(x.tolist(), c.tolist())])
    scale = np.abs(rates_i).max(axis=0)            # each state's derivative against its own size
    assert np.all(np.abs(rates_c - rates_i) <= 1e-12 * scale)
    step_c = np.array([son_nomoto_rk4(tuple(a), b[0], b[1], 0.05, k) for a, b in zip(x.tolist(), c.tolist())])
    step_i = np.array([interpreted(son_nomoto_rk4)(tuple(a), b[0], b[1], 0.05, k)
                       for a, b in zip(x.tolist(), c.tolist())])
    assert np.all(np.abs(step_c - step_i) <= 1e-12 * np.maximum(np.abs(step_i).max(axis=0), 1e-300))
    # the model's own entry points are the kernels
    assert np.array_equal(model.derivatives(x[0], c[0]), rates_c[0])
    assert np.array_equal(model.step(x[0], c[0], 0.05), step_c[0])


def test_the_stack_kernels_equal_their_interpreted_source():
    rng = np.random.default_rng(3)
    K, n = 4, 37
    W = rng.standard_normal((K, n, n + 10))
    X = rng.standard_normal((K, n + 10))
    S_c, S_i = np.empty((K, n + 5)), np.empty((K, n + 5))
    stack._linear_step(W, X, S_c)
    interpreted(stack._linear_step)(W, X, S_i)
    assert np.allclose(S_c, S_i, rtol=1e-13, atol=1e-13 * np.abs(S_i).max())
    assert np.array_equal(S_c[:, n:], X[:, n + 5:])     # the new F is the next step's F_prev
    assert np.allclose(S_c[:, :n], np.einsum("kij,kj->ki", W, X), rtol=1e-12, atol=1e-12 * np.abs(S_i).max())

    nc = 50
    args = dict(phase0=rng.uniform(0, 6, nc), omega=rng.uniform(0.3, 1.5, nc), k_cos=rng.uniform(-0.2, 0.2, nc),
                k_sin=rng.uniform(-0.2, 0.2, nc), vn=6.0, ve=-1.0, h=0.05, amp=rng.uniform(0, 0.3, nc),
                slope=np.full(nc, 0.5), offset=rng.uniform(0.1, 0.3, nc), psi=0.4, U=7.0, V0_over_g=0.02,
                RT=rng.standard_normal((5 * K, 8 * nc)), coef=np.empty(8 * nc))
    ph_c, F_c, ph_i, F_i = np.empty(nc), np.empty(5 * K + 1), np.empty(nc), np.empty(5 * K + 1)
    assert stack._wave_forces(**args, phase=ph_c, F=F_c)
    assert interpreted(stack._wave_forces)(**dict(args, coef=np.empty(8 * nc)), phase=ph_i, F=F_i)
    assert np.allclose(ph_c, ph_i, rtol=1e-14, atol=0)
    assert np.allclose(F_c, F_i, rtol=1e-12, atol=1e-12 * np.abs(F_i).max())
    # against the sum it stands for: F = RT [Re, Im of b, b w, b tau, b tau w], eta = sum Re b
    a = args
    theta = a["phase0"] + a["h"] * (a["omega"] + a["vn"] * a["k_cos"] + a["ve"] * a["k_sin"])
    b = a["amp"] * np.exp(1j * theta)
    w = a["slope"] * a["psi"] + a["offset"]
    tau = a["V0_over_g"] * (a["omega"] + a["U"] * (np.cos(a["psi"]) * a["k_cos"] + np.sin(a["psi"]) * a["k_sin"]))
    parts = [b, b * w, b * tau, b * tau * w]
    coef = np.concatenate([x for p in parts for x in (p.real, p.imag)])
    assert np.allclose(ph_c, theta, rtol=1e-14, atol=0)
    assert np.allclose(F_c[:-1], a["RT"] @ coef, rtol=1e-12, atol=1e-12 * np.abs(F_i).max())
    assert F_c[-1] == pytest.approx(np.sum(b.real), rel=1e-12)
    # a component outside its cell: nothing computed, nothing written
    ph_x, F_x = np.full(nc, 7.0), np.full(5 * K + 1, 7.0)
    assert not stack._wave_forces(**dict(args, offset=np.full(nc, 0.9)), phase=ph_x, F=F_x)
    assert np.all(ph_x == 7.0) and np.all(F_x == 7.0)

    # the phasors carried along (the fused step's form): the same phases and forces as evaluating e^{i theta}, with
    # the course's part of the phase step both within the series' range and beyond it (cos and sin)
    eps1 = np.abs(args["h"] * (args["vn"] * args["k_cos"] + args["ve"] * args["k_sin"])).max()
    edge = 0.98 * stack.SERIES_ROTATION_MAX / eps1          # the series up to the edge of its range
    for k_scale in (1.0, edge, 30.0):
        kw = dict(args, k_cos=args["k_cos"] * k_scale, k_sin=args["k_sin"] * k_scale)
        eps = kw["h"] * (kw["vn"] * kw["k_cos"] + kw["ve"] * kw["k_sin"])
        assert (np.abs(eps).max() <= stack.SERIES_ROTATION_MAX) == (k_scale < 30.0)
        ph_t, F_t = np.empty(nc), np.empty(5 * K + 1)
        assert stack._wave_forces(**kw, phase=ph_t, F=F_t)
        z0 = np.array([np.cos(kw["phase0"]), np.sin(kw["phase0"])])
        rot = np.array([np.cos(kw["omega"] * kw["h"]), np.sin(kw["omega"] * kw["h"])])
        rk = {k: v for k, v in kw.items() if k not in ("phase",)}
        for fn in (stack._rotated_wave_forces, interpreted(stack._rotated_wave_forces)):
            ph_r, z_r, F_r = np.empty(nc), np.empty((2, nc)), np.empty(5 * K + 1)
            assert fn(**dict(rk, coef=np.empty(8 * nc)), z0=z0, rot=rot, phase=ph_r, z=z_r, F=F_r)
            assert np.array_equal(ph_r, ph_t)
            assert np.allclose(z_r, [np.cos(ph_t), np.sin(ph_t)], rtol=0, atol=1e-14)
            assert np.allclose(F_r, F_t, rtol=0, atol=1e-13 * np.abs(F_t).max())
        z_x = np.full((2, nc), 7.0)
        assert not stack._rotated_wave_forces(**dict(rk, offset=np.full(nc, 0.9)), z0=z0, rot=rot, phase=ph_x,
                                              z=z_x, F=F_x)
        assert np.all(z_x == 7.0) and np.all(ph_x == 7.0) and np.all(F_x == 7.0)


_RUN = """
import json, math, sys
from hydro import compiled
from hydro.coupled import SteeredShipSimulation
from hydro.timedomain.simulation import RegularWaveSpec
sim = SteeredShipSimulation.from_file(sys.argv[1], dt=0.1)
sim.set_waves(RegularWaveSpec(1.0, 10.0, direction_deg=270.0), ramp_s=10.0)
sim.set_rudder(math.radians(15.0))
rows = []
for k in range(1, 1201):
    o = sim.advance_to(0.1 * k)
    rows.append([o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.speed, o.drift_angle, o.shaft_rpm])
print(json.dumps({"compiled": compiled.COMPILED, "rows": rows}))
"""


def test_a_steered_run_interpreted_equals_the_compiled_run(three_speed_table_path):
    """120 s of a 15-deg turn in a regular beam sea: every pose component with the kernels interpreted equals the
    compiled run to 1e-9 of its own size."""
    out = {}
    for mode in ("1", "0"):
        env = dict(os.environ, HYDRO_JIT=mode, PYTHONPATH=ROOT)
        p = subprocess.run([sys.executable, "-c", _RUN, three_speed_table_path], capture_output=True, text=True,
                           env=env, timeout=300, cwd=ROOT)
        assert p.returncode == 0, p.stderr[-2000:]
        out[mode] = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["1"]["compiled"] and not out["0"]["compiled"]
    a, b = np.array(out["1"]["rows"]), np.array(out["0"]["rows"])
    assert abs(a[-1, 5] - a[0, 5]) > math.radians(20.0)        # it turned
    assert np.all(np.abs(a - b) <= 1e-9 * np.abs(b).max(axis=0))

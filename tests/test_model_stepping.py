"""The steady per-step path of ShipMotionModel (constant gains: phasors advanced by multiplication, one product for
force and elevation, one [Phi | G0 | G1] product) against the general step, which evaluates every phase with exp."""

import math

import numpy as np
import pytest

from hydro.tables.table import load_tables
from hydro.timedomain.model import MemoryModel, ShipMotionModel
from hydro.timedomain.waves import CrossFade, IrregularSea, RegularWave


@pytest.fixture(scope="module")
def tab(small_table_path):
    t = load_tables(small_table_path)
    return t, MemoryModel.from_tables(t)


def _sea(t, direction=-90.0, seed=1, **kw):
    return IrregularSea("jonswap", hs=3.0, tp=10.0, direction_deg=direction, spreading_s=10.0, n_frequencies=12,
                        n_directions=7, seed=seed, omega_range=(t.omega[0] * 1.001, t.omega[-1] * 0.999), **kw)


def _trajectory(model, n, general):
    if general:
        model._advance_steady = lambda: False  # the general path for every step
    out = np.zeros((n, 12))
    for k in range(n):
        o = model.step()
        out[k] = [o.t, o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.v, o.w, o.p, o.r, o.wave_elevation]
    return out, model.state.copy()


def _compare(a, b):
    (ta, sa), (tb, sb) = a, b
    scale = np.abs(tb).max(axis=0)  # per output
    assert np.all(np.abs(ta - tb).max(axis=0) <= 1e-9 * np.maximum(scale, 1e-300)), np.abs(ta - tb).max(axis=0) / scale
    assert np.abs(sa - sb).max() <= 1e-9 * np.abs(sb).max()


@pytest.mark.parametrize("beta0", [0.0, -5.0])
def test_steady_steps_equal_general_steps_through_ramp_heading_and_drift_changes(tab, beta0):
    t, mem = tab

    def run(general):
        m = ShipMotionModel(t, mem, dt=0.05, heading_deg=30.0, beta0_deg=beta0)
        m.set_sea_state_with_ramp(_sea(t, t_ramp=20.0))  # 400 ramp steps on the general path, then steady
        a, _ = _trajectory(m, 1500, general)             # > _RESYNC_STEPS steady steps in a row
        m.set_heading(45.0)
        b, _ = _trajectory(m, 300, general)
        m.set_drift(beta0 - 3.0)
        c, s = _trajectory(m, 300, general)
        m.advance_to(m.t + 0.123)  # a partial step in between: the general path
        d, s = _trajectory(m, 300, general)
        return np.vstack([a, b, c, d]), s

    _compare(run(False), run(True))


def test_steady_steps_after_a_block_run_reset_and_cross_fade(tab):
    t, mem = tab

    def run(general):
        m = ShipMotionModel(t, mem, dt=0.05, heading_deg=10.0, beta0_deg=-5.0)
        m.set_sea_state_with_ramp(_sea(t))
        a, _ = _trajectory(m, 300, general)
        m.run(200)  # the block path changes the phases: the steady path must take them up
        b, _ = _trajectory(m, 300, general)
        m.set_sea_state_with_ramp(CrossFade(_sea(t), _sea(t, direction=0.0, seed=2), t_start=m.t, duration=5.0))
        c, _ = _trajectory(m, 400, general)
        m.reset()
        m.set_sea_state_with_ramp(RegularWave(1.0, 9.0, direction_deg=-60.0))
        d, s = _trajectory(m, 300, general)
        return np.vstack([a, b, c, d]), s

    _compare(run(False), run(True))


def test_calm_water_steps(tab):
    t, mem = tab
    m = ShipMotionModel(t, mem, dt=0.05, beta0_deg=-5.0)
    m.state[5] = 0.1  # a sway velocity decays; no waves
    m.step(10)
    g = ShipMotionModel(t, mem, dt=0.05, beta0_deg=-5.0)
    g.state[5] = 0.1
    g._advance_steady = lambda: False
    g.step(10)
    assert np.allclose(m.state, g.state, rtol=0, atol=1e-14 * np.abs(g.state).max())
    assert m.wave_elevation() == 0.0 and math.isclose(m.t, g.t)


def test_block_run_with_the_fitted_memory_equals_stepping(tab):
    """run(n) (modal recursion over every memory state, gains folded in once the ramp is over) against n steps."""
    t, mem = tab
    assert mem.n_states > 20

    def make():
        m = ShipMotionModel(t, mem, dt=0.05, heading_deg=20.0, beta0_deg=-5.0)
        m.set_sea_state_with_ramp(_sea(t, t_ramp=15.0))  # the ramp ends inside the second chunk
        return m

    a, b = make(), make()
    steps = [a.step() for _ in range(2000)]
    r = b.run(2000, chunk=256)
    qa = np.array([o.motions for o in steps])
    ea = np.array([o.wave_elevation for o in steps])
    scale = np.abs(qa).max(axis=0)  # per mode
    assert np.all(np.abs(qa - r["motions"]).max(axis=0) <= 1e-9 * scale)
    assert np.abs(ea - r["wave_elevation"]).max() <= 1e-9 * np.abs(ea).max()
    assert np.abs(a.state - b.state).max() <= 1e-9 * np.abs(a.state).max() and a.t == pytest.approx(b.t, abs=1e-9)

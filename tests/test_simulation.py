"""hydro.timedomain.simulation.ShipSimulation: the adapters' API (any step length, checked inputs that leave the state
untouched when refused, sea-state cross-fades, reset, the shared fit cache)."""

import math

import numpy as np
import pytest

from hydro.timedomain.simulation import (InputError, IrregularSeaSpec, RegularWaveSpec, ShipSimulation, load_model_data,
                              relative_wave_direction)
from hydro.tables.table import TableError


@pytest.fixture(scope="session")
def table_path(small_table_path):
    return small_table_path


SEA = IrregularSeaSpec(hs=2.5, tp=11.0, direction_deg=270.0, spreading_s=6.0, n_frequencies=20, n_directions=5,
                       seed=4)


def _trajectory(sim, times):
    return np.array([[o.north, o.east, o.down, o.roll, o.pitch, o.yaw] for o in (sim.advance_to(t) for t in times)])


def test_fit_is_cached_per_file(table_path):
    assert load_model_data(table_path) is load_model_data(table_path)
    with pytest.raises(TableError, match="does not exist"):
        load_model_data(table_path + ".missing")


def test_communication_steps_agree_to_the_integrator_accuracy(table_path):
    """Steps of 0.05 (= dt), 0.2 (4 internal steps) and 0.013 s (shorter partial steps) reach the same states at
    common times: exactly for whole multiples of dt, to the first-order-hold interpolation error otherwise."""
    runs = {}
    for h in (0.05, 0.2, 0.013):
        sim = ShipSimulation.from_file(table_path, dt=0.05, beta0_deg=-5.0)
        sim.set_waves(SEA, ramp_s=20.0)
        n = int(round(120.0 / h))
        tr = _trajectory(sim, [k * h for k in range(1, n + 1)])
        runs[h] = (np.arange(1, n + 1) * h, tr)
    t05, r05 = runs[0.05]
    t2, r2 = runs[0.2]
    idx = np.searchsorted(t05, t2 - 1e-9)
    scale = np.abs(r05[:, 2:]).max(axis=0)
    assert np.all(np.abs(r2[:, 2:] - r05[idx, 2:]).max(axis=0) < 1e-9 * scale)
    t013, r013 = runs[0.013]
    common = [k for k, t in enumerate(t013) if abs(t / 0.05 - round(t / 0.05)) < 1e-6]  # multiples of 0.65 s
    j = [int(round(t013[k] / 0.05)) - 1 for k in common]
    assert len(common) > 100
    assert np.all(np.abs(r013[common, 2:] - r05[j, 2:]).max(axis=0) < 2e-3 * scale)


def test_refused_inputs_leave_the_state_untouched(table_path):
    sim = ShipSimulation.from_file(table_path, dt=0.05)
    sim.set_waves(RegularWaveSpec(1.0, 10.0, 270.0), ramp_s=10.0)
    sim.advance_to(30.0)
    state, spec, beta, heading = sim.model.state.copy(), sim.spec, sim.model.beta0, sim.model.heading
    bad = [lambda: sim.set_drift(float("nan")), lambda: sim.set_drift(sim.max_drift_deg + 0.1),
           lambda: sim.set_heading(float("inf")), lambda: sim.set_drift("5"),
           lambda: sim.set_waves(RegularWaveSpec(1.0, 100.0, 0.0)),      # period outside the table
           lambda: sim.set_waves(RegularWaveSpec(-1.0, 10.0, 0.0)),
           lambda: sim.set_waves(RegularWaveSpec(8.0, 7.0, 0.0)),        # steeper than breaking (limit 5.5 m)
           lambda: sim.set_waves(IrregularSeaSpec(hs=float("nan"), tp=10.0)),
           lambda: sim.set_waves(IrregularSeaSpec(hs=15.0, tp=7.0)),  # steeper than breaking
           lambda: sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, n_frequencies=0)),
           lambda: sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, spectrum="bretschneider")),
           lambda: sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, seed=-1)),
           lambda: sim.set_waves("jonswap"), lambda: sim.set_waves(RegularWaveSpec(1.0, 10.0), ramp_s=-1.0),
           lambda: sim.advance_to(10.0), lambda: sim.advance_to(float("nan"))]
    for f in bad:
        with pytest.raises(InputError):
            f()
        assert np.array_equal(sim.model.state, state) and sim.spec is spec
        assert sim.model.beta0 == beta and sim.model.heading == heading and sim.t == 30.0


def test_sea_state_change_cross_fades_and_drops_the_old_components(table_path):
    sim = ShipSimulation.from_file(table_path, dt=0.05)
    sim.set_waves(RegularWaveSpec(1.0, 9.0, 270.0), ramp_s=10.0)
    sim.advance_to(100.0)
    sim.set_waves(SEA, ramp_s=40.0)
    assert len(sim.model._components) == 1 + 100     # both seas during the fade
    elev = []
    for k in range(1, 801):
        elev.append(sim.advance_to(100.0 + 0.05 * k).wave_elevation)
    assert len(sim.model._components) == 100          # the regular wave is gone after the fade
    # fade out to calm: the elevation goes to zero and the components are dropped
    sim.set_waves(None, ramp_s=20.0)
    sim.advance_to(sim.t + 20.0)
    assert sim.model._components is None and sim.outputs().wave_elevation == 0.0
    assert np.isfinite(elev).all()


def test_cross_fade_is_continuous(table_path):
    """The elevation at the ship has no jump when the sea state changes or when a finished fade is collapsed."""
    sim = ShipSimulation.from_file(table_path, dt=0.05)
    sim.set_waves(RegularWaveSpec(1.0, 9.0, 270.0), ramp_s=5.0)
    sim.advance_to(50.0)
    sim.set_waves(RegularWaveSpec(0.5, 12.0, 180.0), ramp_s=10.0)
    z = [sim.advance_to(50.0 + 0.05 * k).wave_elevation for k in range(1, 400)]
    dz = np.abs(np.diff(z))
    assert dz.max() < 0.05 * 2 * math.pi / 9.0 * 1.0 * 1.5  # |dz/dt| <= a omega, with margin


def test_reset_restores_the_initial_state(table_path):
    sim = ShipSimulation.from_file(table_path, dt=0.05, heading_deg=30.0, beta0_deg=-5.0, north=10.0)
    sim.set_waves(SEA, ramp_s=10.0)
    a = _trajectory(sim, np.arange(1, 401) * 0.05)
    sim.set_drift(3.0)
    sim.set_heading(80.0)
    sim.reset()
    assert sim.t == 0.0 and sim.spec is None and sim.outputs().north == 10.0
    sim.set_waves(SEA, ramp_s=10.0)
    b = _trajectory(sim, np.arange(1, 401) * 0.05)
    assert np.array_equal(a, b)


def test_relative_direction_and_enu(table_path):
    assert relative_wave_direction(0.0, 90.0) == 270.0   # beam waves from port of a ship heading north: from west
    assert relative_wave_direction(45.0, 0.0) == 45.0
    sim = ShipSimulation.from_file(table_path, heading_deg=90.0)
    sim.advance_to(10.0)
    e = sim.enu()
    U = sim.tables.speed[0]
    assert e.position[0] == pytest.approx(10.0 * U) and abs(e.position[1]) < 1e-9  # heading east: +x in ENU
    assert e.yaw == pytest.approx(0.0, abs=1e-12)


def test_a_table_path_that_is_not_a_regular_file_is_refused_before_it_is_read(tmp_path):
    """A FIFO (open() would block until a writer comes) and a character device (/dev/zero: reading never ends)."""
    import os

    fifo = tmp_path / "table.npz"
    os.mkfifo(fifo)
    import threading

    for path in (str(fifo), "/dev/zero", str(tmp_path)):
        result = {}

        def load(p=path):
            try:
                load_model_data(p)
            except Exception as exc:  # noqa: BLE001 - judged below
                result["exc"] = exc

        th = threading.Thread(target=load, daemon=True)  # without the check a FIFO or /dev/zero never returns
        th.start()
        th.join(timeout=10.0)
        assert not th.is_alive(), f"{path}: load_model_data did not return"
        assert isinstance(result.get("exc"), TableError) and "not a regular file" in str(result["exc"]), result

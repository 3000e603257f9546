"""The frequency and time domains under drift, side by side (docs/theory/timedomain.md section 5).

For a table and its fitted fluid memory, per (beta0, chi, omega):
  - ``td_steady_state``: the time-domain model (hydro.timedomain.model) in a regular wave of unit amplitude, its
    steady state fitted by least squares at the true encounter frequency omega_e = omega_e0 + nu0 V0;
  - ``fd_with_model_stiffness``: the frequency-domain solution of the exact-shift treatment (hydro.strip.response,
    encounter="exact") with the model's own stiffness and viscous damping: the time-domain model replaces the
    free ship's Munk yaw moment (the lateral rows of the speed stiffness) by course-keeping springs
    (ShipMotionModel.restoring_matrix) and uses one viscous roll damping (the table's median);
  - ``agreement``: |xi_a - xi_b| / |xi_b| per DOF, judged where the DOF's amplitude is at least `floor` of the wave
    amplitude (sway, heave) or wave slope nu a (roll, pitch, yaw).
"""

from __future__ import annotations

import math

import numpy as np

from hydro.drift import Drift
from hydro.strip.response import _select, drifting_motions, table_parts

__all__ = ["td_steady_state", "fd_with_model_stiffness", "agreement", "FLOOR"]

FLOOR = 0.02


def td_steady_state(tables, memory, beta0_deg, chi_deg, omega, dt=0.05, ramp_s=200.0, settle_s=300.0,
                    settle_periods=30, fit_periods=12, fn_index=0):
    """Complex steady-state motions (5,) per unit wave amplitude of the time-domain model in a regular wave of
    frequency omega [rad/s] from direction chi_deg (heading 0), drift beta0_deg; and the true encounter frequency.
    The wave is switched on over ramp_s (keeps the slow course-keeping mode quiet); after max(settle_s,
    settle_periods encounter periods) a sinusoid at the true encounter frequency plus a constant and a linear trend
    is fitted over fit_periods periods."""
    from hydro.timedomain.model import ShipMotionModel
    from hydro.timedomain.waves import RegularWave

    m = ShipMotionModel(tables, memory, dt=dt, fn_index=fn_index, beta0_deg=beta0_deg)
    m.set_sea_state_with_ramp(RegularWave(1.0, 2 * math.pi / omega, direction_deg=-chi_deg, t_ramp=ramp_s))
    g = m.g
    we = float(Drift(beta0_deg).encounter_frequency(omega, omega**2 / g, m.U, math.radians(chi_deg)))
    Te = 2 * math.pi / abs(we)
    n_settle = int((ramp_s + max(settle_s, settle_periods * Te)) / dt)
    n_fit = int(fit_periods * Te / dt)
    m.run(n_settle)
    r = m.run(n_fit)
    ts, qs = r["t"], r["motions"]
    X = np.c_[np.cos(we * ts), np.sin(we * ts), np.ones_like(ts), ts - ts.mean()]
    coef, *_ = np.linalg.lstsq(X, qs, rcond=None)
    return coef[0] - 1j * coef[1], we


def fd_with_model_stiffness(tables, memory, model, beta0_deg, chi_index, omega_index, fn_index=0):
    """(xi (5,), omega_e) of the exact-shift frequency-domain solution at one table point, with the time-domain
    model's own stiffness and viscous damping (see the module docstring)."""
    from hydro.strip.response import _TableImpedance

    a = tables.arrays
    p = _select(table_parts(tables, fn_index, chi_index), [omega_index])
    spl = _TableImpedance(tables, fn_index)
    Bv_model = np.asarray(model.B_visc, float)

    def impedance_at(w, parts):
        A1, B1, _, Zc = spl(w, parts)
        return A1, B1, np.broadcast_to(Bv_model, A1.shape), Zc

    C_model = model.restoring_matrix() - memory.C_speed  # the table's A(omega) holds the speed stiffness
    V0 = Drift(beta0_deg).lateral_velocity(float(a["speed"][fn_index]))
    p = type(p)(**{**p.__dict__, "B_visc": np.broadcast_to(Bv_model, p.A1.shape)})
    we, xi, *_ = drifting_motions(p, np.asarray(a["M"]), C_model, V0, tables.metadata["ship"]["g"], "exact",
                                  impedance_at, reuse_zero_drift=False)
    return xi[0], float(we[0])


def agreement(xi, ref, omega, g, floor=FLOOR):
    """(relative error per DOF (5,), judged mask (5,)): |xi - ref| / |ref| for DOFs with |ref| >= floor per unit wave
    amplitude (sway, heave) or wave slope (roll, pitch, yaw)."""
    nu = omega**2 / g
    scale = np.array([1.0, 1.0, nu, nu, nu])
    amp = np.abs(ref)
    judged = amp / scale >= floor
    err = np.abs(xi - ref) / np.where(amp > 0, amp, 1.0)
    return err, judged

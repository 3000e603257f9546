"""The adapters' API: one time-domain simulation of a ship from a table file, with the inputs co-simulation and
ROS users set (drift angle, heading, sea state), checked against the table, and the outputs in NED (the model's)
or ENU (REP 103, hydro.timedomain.frames). The CLI (`hydro simulate`), the FMU (fmu/) and the ROS 2 node (ros2_node/) all drive
this class; none of them holds physics of its own.

    sim = ShipSimulation.from_file("s175_fn015.npz", dt=0.05, heading_deg=0.0)
    sim.set_waves(IrregularSeaSpec(hs=3.0, tp=10.0, direction_deg=90.0), ramp_s=30.0)
    sim.set_drift(-5.0)
    sim.advance_to(10.0)
    sim.outputs()          # hydro.timedomain.model.ModelOutputs (NED position, FRD Euler angles and body velocities)
    sim.enu()              # hydro.timedomain.frames.EnuPose (REP 103)

Wave directions here are compass directions the waves come FROM, in degrees clockwise from north (NED), as in
hydro.timedomain.waves and the model; `relative_wave_direction` converts the tables' relative angle chi (0 head seas, 90 from
port) for a heading: mu = psi0 - chi. A change of sea state during a run cross-fades the old sea into the new one
over `ramp_s` seconds (variance monotone, hydro.timedomain.waves.CrossFade); the first sea state is ramped up from calm.
"""

from __future__ import annotations

import hashlib
import math
import os
import threading
from dataclasses import dataclass, field

import numpy as np

from hydro.limits import check_advance_steps
from hydro.timedomain import waves as W
from hydro.timedomain.frames import EnuPose, ned_to_enu, specific_force_flu
from hydro.timedomain.model import InputError, MemoryModel, ModelOutputs, ShipMotionModel
from hydro.timedomain.model import check_angle
from hydro.timedomain.model import check_finite as _finite

__all__ = ["ShipSimulation", "RegularWaveSpec", "IrregularSeaSpec", "InputError", "relative_wave_direction",
           "load_model_data", "check_wave_spec", "ImuOutputs", "RUN_COLUMNS", "output_row", "iter_run", "run", "plot_run"]

# the steepest regular wave the linear model accepts (H/lambda; Stokes' limit is 1/7)
MAX_STEEPNESS = 1.0 / 7.0
# the largest turn rate of the mean course imu() accepts [rad/s] (57 deg/s; ships turn at a few deg/s)
MAX_TURN_RATE = 1.0


def relative_wave_direction(heading_deg: float, chi_deg: float) -> float:
    """Compass direction (deg, waves come from) of waves meeting a ship of heading psi0 at the tables' chi."""
    return float((heading_deg - chi_deg) % 360.0)


@dataclass(frozen=True)
class RegularWaveSpec:
    """A regular wave: amplitude [m], period [s], direction_deg (compass, comes from), phase [rad]."""

    amplitude: float
    period: float
    direction_deg: float = 0.0
    phase: float = 0.0


@dataclass(frozen=True)
class IrregularSeaSpec:
    """An irregular sea: JONSWAP (gamma) or Pierson-Moskowitz ("pm") of significant height hs [m] and peak period
    tp [s] from compass direction direction_deg; spreading_s = 0 for long-crested, else cos-2s spreading with
    n_directions directions per frequency; n_frequencies frequencies; seed for reproducibility."""

    hs: float
    tp: float
    direction_deg: float = 0.0
    spectrum: str = "jonswap"
    gamma: float = 3.3
    spreading_s: float = 0.0
    n_frequencies: int = 200
    n_directions: int = 15
    seed: int = 1


@dataclass(frozen=True)
class ImuOutputs:
    """What a body-fixed inertial sensor at the model's reference point measures, in REP 103 frames: orientation
    (x, y, z, w) of FLU in ENU, angular velocity [rad/s] and specific force (acceleration minus gravity) [m/s^2] in
    FLU: at rest and level (0, 0, +g) (docs/theory/imu.md)."""

    orientation: tuple
    angular_velocity: tuple
    linear_acceleration: tuple


@dataclass
class _ModelData:
    tables: object
    memory: MemoryModel


_CACHE: dict = {}
_CACHE_LOCK = threading.Lock()

#: environment variable naming a directory where load_model_data keeps its memory fits for other processes
#: (opt-in; unset: the fits are kept in the process only)
MEMORY_CACHE_ENV = "HYDRO_MEMORY_CACHE"
_MEMORY_ARRAYS = ("A_inf", "B_inf", "C_speed", "Ar", "Br", "Cr")


def _fit_code_fingerprint() -> str:
    """sha256 of the fitting code: the source of hydro/timedomain/memory/, model.py and the hydro modules they import
    (constants, limits), and the numpy and scipy versions. A fit kept on disk by other code is never used."""
    global _FIT_CODE
    if _FIT_CODE is None:
        import pathlib

        import scipy

        here = pathlib.Path(__file__).resolve().parent
        h = hashlib.sha256(f"numpy {np.__version__} scipy {scipy.__version__}".encode())
        for f in (sorted((here / "memory").glob("*.py")) + [here / "model.py", here.parent / "constants.py",
                                                             here.parent / "limits.py"]):
            h.update(f.name.encode() + b"\0" + f.read_bytes() + b"\0")
        _FIT_CODE = h.hexdigest()
    return _FIT_CODE


_FIT_CODE = None


def _disk_cache_file(key):
    """The file of a fit in the directory named by $HYDRO_MEMORY_CACHE, or None if the variable is unset or empty."""
    folder = os.environ.get(MEMORY_CACHE_ENV, "")
    if not folder:
        return None
    table_sha, fn_index, r2_target = key
    name = hashlib.sha256(f"{table_sha} {fn_index} {r2_target!r} {_fit_code_fingerprint()}".encode()).hexdigest()
    return os.path.join(folder, f"memory-{name}.npz")


def _read_fit(path):
    """The MemoryModel kept in a cache file, or None if there is none or it cannot be read (then it is refitted)."""
    import json
    import zipfile

    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: np.array(z[k], dtype=float) for k in _MEMORY_ARRAYS}
            report = [tuple(row) for row in json.loads(str(z["report"]))]
            fitted_order, change = (float(v) for v in z["reduction"])
    except (OSError, EOFError, zipfile.BadZipFile, KeyError, ValueError, TypeError):
        return None
    return MemoryModel(**arrays, report=report, fitted_order=int(fitted_order), reduction_change=change)


def _write_fit(path, memory):
    """Keep a fit for other processes: written to a temporary file in the same folder and renamed into place (a
    reader sees the whole file or none); a folder that cannot be written is not an error (the fit is just not kept)."""
    import json
    import tempfile

    report = [[str(name), int(order), float(r2r), float(r2i), float(r2k), None if passive is None else bool(passive)]
              for name, order, r2r, r2i, r2k, passive in memory.report]
    try:
        os.makedirs(os.path.dirname(path), exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, **{k: getattr(memory, k) for k in _MEMORY_ARRAYS}, report=np.array(json.dumps(report)),
                         reduction=np.array([memory.fitted_order, memory.reduction_change], float))
            os.replace(tmp, path)
        except BaseException:
            os.unlink(tmp)
            raise
    except OSError:
        pass


def load_model_data(path: str, fn_index: int = 0, r2_target: float = 0.99999) -> _ModelData:
    """The tables of a file and the fluid-memory fit to them, cached per (file content, fn, target): every user in
    the process shares one fit - FMU instances (each host extracts its FMU, table included, to a folder of its own),
    resets, node restarts, the CLI. With $HYDRO_MEMORY_CACHE naming a directory, the fit is also kept there for
    other processes, keyed on the same triple and on the fitting code (hydro/timedomain/memory/, model.py).
    Raises hydro.tables.table.TableError for a missing or malformed file."""
    from hydro.tables.table import load_tables, read_table_file

    if isinstance(fn_index, bool) or not isinstance(fn_index, (int, np.integer)) or fn_index < 0:
        raise InputError(f"fn_index = {fn_index!r} must be a non-negative integer (an index of the table's Froude "
                         f"numbers)")
    blob = read_table_file(path)  # a regular file of bounded size, read once (a FIFO or /dev/zero is refused)
    key = (hashlib.sha256(blob).hexdigest(), int(fn_index), float(r2_target))
    with _CACHE_LOCK:
        data = _CACHE.get(key)
        if data is None:
            tables = load_tables(path, data=blob)
            if not 0 <= fn_index < tables.fn.size:
                raise InputError(f"fn_index {fn_index} outside the table's {tables.fn.size} Froude number(s)")
            data = _CACHE[key] = _ModelData(tables, _kept_or_fitted(tables, key))
    return data


def _kept_or_fitted(tables, key) -> MemoryModel:
    """The memory fit of key = (table sha256, fn_index, r2_target): the one kept in $HYDRO_MEMORY_CACHE if there is
    one, else fitted (and kept there when the variable is set)."""
    cache_file = _disk_cache_file(key)
    memory = _read_fit(cache_file) if cache_file else None
    if memory is None:
        memory = MemoryModel.from_tables(tables, fn_index=key[1], r2_target=key[2])
        if cache_file:
            _write_fit(cache_file, memory)
    return memory


def load_model_data_all(path: str, r2_target: float = 0.99999, workers: int | None = None) -> list:
    """load_model_data for every Froude number of a table (a steered ship's speeds), the file read and hashed once:
    the fits not yet cached are computed in up to `workers` threads (default: the machine's cores, at most the
    number of fits; 1: one after the other), each the same fit as load_model_data's (or the one kept in
    $HYDRO_MEMORY_CACHE), with one BLAS thread while they run (the fits' large array operations release the GIL:
    ~1.5x on two cores), and cached."""
    import concurrent.futures

    from threadpoolctl import threadpool_limits

    from hydro.tables.table import load_tables, read_table_file

    blob = read_table_file(path)
    digest = hashlib.sha256(blob).hexdigest()
    tables = load_tables(path, data=blob)
    keys = [(digest, k, float(r2_target)) for k in range(tables.fn.size)]
    missing = [key for key in keys if key not in _CACHE]
    workers = min(len(missing), os.cpu_count() or 1) if workers is None else min(int(workers), len(missing))
    if workers > 1:
        with threadpool_limits(limits=1, user_api="blas"), \
                concurrent.futures.ThreadPoolExecutor(max_workers=workers) as pool:
            fits = list(pool.map(lambda key: _kept_or_fitted(tables, key), missing))
    else:
        fits = [_kept_or_fitted(tables, key) for key in missing]
    with _CACHE_LOCK:
        for key, memory in zip(missing, fits):
            _CACHE.setdefault(key, _ModelData(tables, memory))
        return [_CACHE[key] for key in keys]


def check_wave_spec(tables, spec, t_ramp: float = 0.0, t_start: float = 0.0):
    """Raise InputError if a wave spec cannot be represented with this table (its frequency range, steepness,
    spectrum parameters); returns the sea state it describes (switched on over t_ramp seconds from t_start). Needs
    the table only: callers check a sea state before the memory fit."""
    if spec is None:
        return None
    lo, hi = float(tables.omega[0]), float(tables.omega[-1])
    g = float(tables.metadata["ship"]["g"])
    if isinstance(spec, RegularWaveSpec):
        a = _finite("wave amplitude", spec.amplitude)
        T = _finite("wave period", spec.period)
        mu = check_angle("wave direction", spec.direction_deg)
        ph = check_angle("wave phase", spec.phase, "rad")
        if a < 0:
            raise InputError(f"wave amplitude {a} m must be >= 0")
        if T <= 0:
            raise InputError(f"wave period {T} s must be > 0")
        w = 2 * math.pi / T
        Tlo, Thi = 2 * math.pi / hi, 2 * math.pi / lo
        if not lo * (1 - 1e-9) <= w <= hi * (1 + 1e-9):
            raise InputError(f"wave period {T:g} s outside the table's range {Tlo:.2f}-{Thi:.2f} s")
        lam = 2 * math.pi * g / w**2
        if 2 * a / lam > MAX_STEEPNESS:
            raise InputError(f"wave amplitude {a:g} m at period {T:g} s is steeper than H/lambda = 1/7 "
                             f"(breaking): at most {MAX_STEEPNESS * lam / 2:.2f} m")
        return W.RegularWave(a, T, direction_deg=mu, phase=ph, g=g, t_ramp=t_ramp, t_start=t_start)
    if isinstance(spec, IrregularSeaSpec):
        hs = _finite("significant wave height hs", spec.hs)
        tp = _finite("peak period tp", spec.tp)
        mu = check_angle("wave direction", spec.direction_deg)
        s = _finite("spreading exponent s", spec.spreading_s)
        if spec.spectrum not in ("jonswap", "pm"):
            raise InputError(f"spectrum must be 'jonswap' or 'pm', got {spec.spectrum!r}")
        gamma = _finite("JONSWAP gamma", spec.gamma)
        if hs <= 0:
            raise InputError(f"significant wave height hs = {hs} m must be > 0")
        if tp <= 0:
            raise InputError(f"peak period tp = {tp} s must be > 0")
        if spec.spectrum == "jonswap" and not 1.0 <= gamma <= 10.0:
            raise InputError(f"JONSWAP gamma = {gamma} must lie in [1, 10]")
        if s < 0:
            raise InputError(f"spreading exponent s = {s} must be >= 0 (0: long-crested)")
        wp = 2 * math.pi / tp
        Tlo, Thi = 2 * math.pi / hi, 2 * math.pi / lo
        if not lo <= wp <= hi:
            raise InputError(f"peak period {tp:g} s outside the table's range {Tlo:.2f}-{Thi:.2f} s")
        for name, v, vmin, vmax in (("n_frequencies", spec.n_frequencies, 1, 5000),
                                    ("n_directions", spec.n_directions, 1, 101)):
            if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or not vmin <= v <= vmax:
                raise InputError(f"{name} = {v!r} must be an integer in [{vmin}, {vmax}]")
        if isinstance(spec.seed, bool) or not isinstance(spec.seed, (int, np.integer)) or spec.seed < 0:
            raise InputError(f"seed = {spec.seed!r} must be a non-negative integer")
        w_range = (max(0.5 * wp, lo * 1.0001), min(5.0 * wp, hi * 0.9999))
        if 4 * hs / (2 * math.pi * g / wp**2) > MAX_STEEPNESS:  # Hmax ~ 2 Hs against the peak wavelength
            raise InputError(f"hs = {hs:g} m at tp = {tp:g} s is steeper than breaking waves allow")
        kw = dict(hs=hs, tp=tp, direction_deg=mu, n_frequencies=int(spec.n_frequencies), seed=int(spec.seed),
                  omega_range=w_range, g=g, t_ramp=t_ramp, t_start=t_start)
        if spec.spectrum == "jonswap":
            kw["gamma"] = gamma
        if s > 0:
            kw.update(spreading_s=s, n_directions=max(2, int(spec.n_directions)))
        try:
            return W.IrregularSea(spec.spectrum, **kw)
        except (TypeError, ValueError) as exc:
            raise InputError(f"sea state of hs = {hs:g} m, tp = {tp:g} s: {exc}") from None
    raise InputError(f"waves must be a RegularWaveSpec, an IrregularSeaSpec or None, got {type(spec).__name__}")


@dataclass
class ShipSimulation:
    """A time-domain simulation with checked inputs (see the module docstring)."""

    tables: object
    memory: MemoryModel
    dt: float = 0.05
    fn_index: int = 0
    heading_deg: float = 0.0
    beta0_deg: float = 0.0
    north: float = 0.0
    east: float = 0.0
    model: ShipMotionModel = field(init=False, repr=False)

    def __post_init__(self):
        self.dt = _finite("dt", self.dt)
        if not 0 < self.dt <= 1.0:
            raise InputError(f"time step dt = {self.dt} s must lie in (0, 1] s")
        self.model = ShipMotionModel(self.tables, self.memory, dt=self.dt, fn_index=self.fn_index,
                                     heading_deg=_finite("heading_deg", self.heading_deg),
                                     beta0_deg=_finite("beta0_deg", self.beta0_deg),
                                     north=_finite("north", self.north), east=_finite("east", self.east))
        self._sea = None          # the hydro.timedomain.waves sea state driving the model
        self._fade_end = None     # end time of a running cross-fade
        self._fade_after = None
        self.spec = None          # the last accepted wave spec

    @classmethod
    def from_file(cls, path: str, **kwargs) -> "ShipSimulation":
        data = load_model_data(path, fn_index=kwargs.get("fn_index", 0))
        return cls(data.tables, data.memory, **kwargs)

    # ------------------------------------------------------------------ limits
    @property
    def omega_range(self) -> tuple[float, float]:
        """Wave frequencies [rad/s] the table covers."""
        return float(self.tables.omega[0]), float(self.tables.omega[-1])

    @property
    def period_range(self) -> tuple[float, float]:
        lo, hi = self.omega_range
        return 2 * math.pi / hi, 2 * math.pi / lo

    @property
    def max_drift_deg(self) -> float:
        return self.model.max_drift_deg

    @property
    def t(self) -> float:
        return self.model.t

    # ------------------------------------------------------------------ inputs
    def check_drift(self, beta0_deg: float) -> float:
        """Raise InputError if the drift angle cannot be applied (not finite, beyond the table's range); no change."""
        return self.model._check_beta(_finite("drift angle beta0", beta0_deg))

    def set_drift(self, beta0_deg: float):
        """Drift angle beta0 [deg] (the paper's sign: V0 = -U beta0, negative = drifting to starboard)."""
        self.model.set_drift(_finite("drift angle beta0", beta0_deg))

    def set_heading(self, heading_deg: float):
        """Heading psi0 of the mean course [deg, clockwise from north]."""
        self.model.set_heading(_finite("heading", heading_deg))

    def check_waves(self, spec, t_ramp: float = 0.0, t_start: float = 0.0):
        """Raise InputError if a wave spec cannot be represented with this table; returns the sea state it
        describes (switched on over t_ramp seconds from t_start): check_wave_spec."""
        return check_wave_spec(self.tables, spec, t_ramp, t_start)

    def set_waves(self, spec, ramp_s: float = 30.0):
        """Change the sea state now: ramp up from calm (first sea) or cross-fade from the present one over ramp_s
        seconds (0: switch at once). spec None: calm (faded out likewise)."""
        ramp_s = _finite("ramp duration", ramp_s)
        if ramp_s < 0:
            raise InputError(f"ramp duration {ramp_s} s must be >= 0")
        t0 = self.model.t
        first = self._sea is None and self._fade_end is None
        new = self.check_waves(spec, t_ramp=ramp_s if first else 0.0, t_start=t0)
        self._collapse_fade()  # a finished fade first; a running one becomes the 'before' of the new fade
        if self._sea is None or ramp_s == 0:
            sea = new
            self._fade_end = self._fade_after = None
        else:
            target = new if new is not None else _Calm.like(self._sea)
            sea = W.CrossFade(self._sea, target, t_start=t0, duration=ramp_s)
            self._fade_end, self._fade_after = t0 + ramp_s, new
        self._sea = sea
        self.model.set_sea_state_with_ramp(sea)
        self.spec = spec

    @property
    def fading(self) -> bool:
        """True while a cross-fade between two sea states runs (its end replaces the components)."""
        return self._fade_end is not None

    def _collapse_fade(self):
        """After a cross-fade has finished, drop the faded-out components (their gain is 0). A change arriving during
        a fade keeps the running fade as the 'before' of the next one (CrossFade chains)."""
        if self._fade_end is not None and self.model.t >= self._fade_end - 1e-9:
            self._sea = self._fade_after
            self.model.set_sea_state_with_ramp(self._sea)
            self._fade_end = self._fade_after = None

    def sea_energy_fraction(self) -> float:
        """Energy of the present irregular sea's components over hs^2/16 (below 1 when the table's frequency range
        cuts the spectrum); 1 for a regular wave or calm."""
        sea = self._fade_after if self._fade_end is not None else self._sea
        if isinstance(sea, W.IrregularSea):
            return float(sea.energy_in_range / sea.energy_target)
        return 1.0

    # ------------------------------------------------------------------ time
    def advance_to(self, t_end: float, outputs: bool = True) -> ModelOutputs | None:
        """Advance to t_end; the outputs there (None with outputs=False, for callers that read the state)."""
        t_end = _finite("target time", t_end)
        if t_end < self.model.t - 1e-9:
            raise InputError(f"target time {t_end} lies before the model time {self.model.t}")
        check_advance_steps(self.model.t, t_end, self.dt)  # before the fade's part step: a refusal changes nothing
        if self._fade_end is not None and t_end > self._fade_end > self.model.t:
            self.model.advance_to(self._fade_end, outputs=False)
            self._collapse_fade()
        out = self.model.advance_to(t_end, outputs=outputs)
        self._collapse_fade()
        return out

    def reset(self):
        """Back to the initial state and calm water (the constructor's heading, drift and position, t = 0)."""
        self.model.reset()
        self.model.set_sea_state_with_ramp(None)
        self._sea = None
        self._fade_end = self._fade_after = None
        self.spec = None

    # ------------------------------------------------------------------ outputs
    def outputs(self) -> ModelOutputs:
        return self.model.outputs()

    def imu(self, turn_rate: float = 0.0, outputs: ModelOutputs | None = None) -> ImuOutputs:
        """The inertial sensor's outputs now (ImuOutputs; docs/theory/imu.md). turn_rate: the rate psi0_dot [rad/s,
        NED sense: positive = turning to starboard] at which the caller turns the mean course by set_heading; it adds
        to the yaw rate and its kinematics to the acceleration (centripetal U psi0_dot, the turning of the drift and
        the sway). With the course frame x along psi0, y starboard, z down, the reference point accelerates by
            a_c = (-psi0_dot (V0 + 2 eta2_dot), eta2_ddot + psi0_dot U - psi0_dot^2 eta2, eta3_ddot),
        eta2, eta3 the wave-induced sway and heave, V0 = -U beta0; a_ned = Rz(psi0) a_c, f = R^T (a_ned - g).
        outputs: this instant's outputs() if the caller has them (saves recomputing them)."""
        rc = _finite("turn rate", turn_rate)
        if abs(rc) > MAX_TURN_RATE:
            raise InputError(f"turn rate {rc:g} rad/s is beyond +-{MAX_TURN_RATE:g} rad/s ({math.degrees(MAX_TURN_RATE):g} "
                             f"deg/s; ships turn at a few deg/s)")
        m = self.model
        o = m.outputs() if outputs is None else outputs
        q, qd, qdd = m.state[0:5], m.state[5:10], m.accelerations()
        V0 = -m.U * m.beta0
        ax, ay = -rc * (V0 + 2.0 * qd[0]), qdd[0] + rc * m.U - rc * rc * q[0]
        c, s = math.cos(m.heading), math.sin(m.heading)
        f = specific_force_flu(o.roll, o.pitch, o.yaw, (c * ax - s * ay, s * ax + c * ay, qdd[1]), m.g)
        e = ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r + rc)
        return ImuOutputs(orientation=e.orientation, angular_velocity=e.angular_velocity,
                          linear_acceleration=(float(f[0]), float(f[1]), float(f[2])))

    def enu(self) -> EnuPose:
        o = self.model.outputs()
        return ned_to_enu(o.north, o.east, o.down, o.roll, o.pitch, o.yaw, o.u, o.v, o.w, o.p, o.q, o.r)


class _Calm(W.SeaState):
    """No waves (the target of a fade-out): an empty component group with zero gain."""

    def __init__(self, g, omega):
        self._components = W.WaveComponents([0.0], [omega], [0.0], [0.0], g=g)

    @classmethod
    def like(cls, sea):
        c = sea.components  # a frequency of the fading sea: inside the table's range
        return cls(c.g, float(c.omega[0]))

    def _groups(self):
        return [(self._components, lambda t: np.zeros_like(np.asarray(t, dtype=float)))]


# ------------------------------------------------------------------------------------------------------------ runs
#: the columns of a run (hydro simulate's CSV): time, NED position [m], Euler angles [rad], FRD body velocities [m/s,
#: rad/s], the wave elevation at the origin [m] and the wave-frequency sway and heave [m]
RUN_COLUMNS = ("t", "north", "east", "down", "roll", "pitch", "yaw", "u", "v", "w", "p", "q", "r",
               "wave_elevation", "sway", "heave")


def output_row(o: ModelOutputs, columns=RUN_COLUMNS) -> list:
    """One row of a run from the model's outputs (`sway`, `heave`: the wave-frequency motions)."""
    extra = {"sway": lambda: o.motions[0], "heave": lambda: o.motions[1]}
    return [float(extra[c]() if c in extra else getattr(o, c)) for c in columns]


def iter_run(sim: ShipSimulation, duration: float, step: float | None = None, columns=RUN_COLUMNS,
             progress=None):
    """Rows of a run, one per communication step (the first at the present time): a generator, so a run of any
    length streams in flat memory. step defaults to the simulation's dt; progress(k, n) is called every ~2 %."""
    step = sim.dt if step is None else float(step)
    if not (math.isfinite(duration) and duration > 0):
        raise InputError(f"duration must be a positive number of seconds, got {duration}")
    if not (math.isfinite(step) and step > 0):
        raise InputError(f"step must be a positive number of seconds, got {step}")
    n = int(round(duration / step))
    t0 = sim.t
    yield output_row(sim.outputs(), columns)
    every = max(1, n // 50)
    for k in range(1, n + 1):
        yield output_row(sim.advance_to(t0 + k * step), columns)
        if progress is not None and k % every == 0:
            progress(k, n)


def run(sim: ShipSimulation, duration: float, step: float | None = None, columns=RUN_COLUMNS, progress=None):
    """A whole run as an array (n + 1, len(columns)) (iter_run collected)."""
    return np.array(list(iter_run(sim, duration, step, columns, progress)), float).reshape(-1, len(columns))


#: the panels of plot_run: (column, scale, unit)
RUN_PANELS = (("wave_elevation", 1.0, "m"), ("heave", 1.0, "m"), ("sway", 1.0, "m"),
              ("roll", 180.0 / math.pi, "deg"), ("pitch", 180.0 / math.pi, "deg"), ("yaw", 180.0 / math.pi, "deg"))


def plot_run(rows, path: str, title: str, columns=RUN_COLUMNS, panels=RUN_PANELS, time_column: str = "t") -> str:
    """Time histories of a run (3 x 2 panels) written atomically to a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hydro.io_utils import atomic_savefig

    rows = np.asarray(rows, float)
    columns = list(columns)
    t = rows[:, columns.index(time_column)]
    fig, axs = plt.subplots(3, 2, figsize=(12, 8), sharex=True)
    for ax, (name, scale, unit) in zip(axs.ravel(), panels):
        ax.plot(t, rows[:, columns.index(name)] * scale, lw=0.8)
        ax.set_ylabel(f"{name} [{unit}]")
        ax.grid(alpha=0.3)
    for ax in axs[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(title)
    atomic_savefig(fig, path)
    return path

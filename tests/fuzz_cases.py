"""Generated bad inputs for the input surfaces of the library and the CLI (contour files, ship files, table files,
command-line sizes and values), the runner that throws them under a time bound and the tally of what happened.

Shared by tests/test_fuzz.py (asserts) and bench/fuzz_report.py (prints the table of docs/robustness.md). Every
case is drawn from a seeded numpy generator, so a run is reproducible and a failing case can be replayed by its
label. Outcomes:

    clear      the input was refused with an error that names it (CLI: 'hydro: error: ...' or argparse's
               'error: argument ...', exit 2; library: the documented exception, message naming the input)
    accepted   the input was valid after all and the result is finite
    unclear    refused, but the message does not name the input
    traceback  any other exception escaped
    hang       the time bound was exceeded
    silent_nan exit 0 (or a returned result) containing NaN or inf
    loss       an input file changed, or a partial output was left behind
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field

import numpy as np

OUTCOMES = ("clear", "accepted", "unclear", "traceback", "hang", "silent_nan", "loss")
BAD_NUMBERS = ["nan", "inf", "-inf", "1e300", "-1e300", "-3", "0", "1e-300", "abc", "", "1e999", "0x10", "--",
               "9" * 30, "-0", "+nan"]


class _Timeout(BaseException):
    """Raised by the alarm inside a case that ran over its time bound (BaseException: no `except Exception` in the
    code under test can swallow it)."""


@contextlib.contextmanager
def time_bound(seconds: float):
    def handler(signum, frame):
        raise _Timeout()

    old = signal.signal(signal.SIGALRM, handler)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


def _digest(path):
    try:
        with open(path, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()
    except OSError:
        return None


@dataclass
class Tally:
    """Outcome counts per surface, and the cases that went wrong (label, outcome, detail)."""

    counts: dict = field(default_factory=dict)
    failures: list = field(default_factory=list)

    def add(self, surface, label, outcome, detail=""):
        row = self.counts.setdefault(surface, dict.fromkeys(OUTCOMES, 0))
        row[outcome] += 1
        if outcome not in ("clear", "accepted"):
            self.failures.append((surface, label, outcome, detail[-400:]))

    def table(self) -> str:
        head = ("| surface | cases | clear errors | accepted (valid, finite) | unclear | tracebacks | hangs | "
                "silent NaN | losses |")
        lines = [head, "|" + "---|" * 9]
        for surface, c in self.counts.items():
            n = sum(c.values())
            lines.append(f"| {surface} | {n} | {c['clear']} | {c['accepted']} | {c['unclear']} | {c['traceback']} | "
                         f"{c['hang']} | {c['silent_nan']} | {c['loss']} |")
        return "\n".join(lines)


# ---------------------------------------------------------------------------------------------------- runners
def run_cli(argv, needles, inputs=(), outputs=(), seconds=20.0):
    """Run hydro.cli.main(argv) in this process under a time bound; (outcome, detail)."""
    from hydro.cli import main

    before = {p: _digest(p) for p in inputs}
    out, err = io.StringIO(), io.StringIO()
    t0 = time.perf_counter()
    try:
        with time_bound(seconds), contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            try:
                rc = main(list(argv))
            except SystemExit as exc:
                rc = int(exc.code or 0)
    except _Timeout:
        return "hang", f"{argv}: over {seconds:g} s"
    except BaseException as exc:  # noqa: BLE001 - that is what is being counted
        import traceback

        return "traceback", f"{argv}: {''.join(traceback.format_exception(exc))}"
    detail = f"{argv}: rc {rc}, {time.perf_counter() - t0:.2f} s, stderr {err.getvalue()!r}"
    if any(_digest(p) != d for p, d in before.items()):
        return "loss", detail + " (an input changed)"
    if rc != 0 and any(os.path.exists(p) and p not in before for p in outputs):
        return "loss", detail + " (an output was left behind after an error)"
    if "Traceback" in err.getvalue():
        return "traceback", detail
    if rc == 0:
        text = out.getvalue().lower()
        bad = any(tok in ("nan", "inf", "-inf") for tok in text.replace(",", " ").split())
        for p in outputs:
            if os.path.isfile(p) and p.endswith(".csv"):
                with open(p) as fh:
                    bad = bad or any(tok in ("nan", "inf", "-inf") for tok in fh.read().lower().replace(",", " ").split())
        return ("silent_nan", detail) if bad else ("accepted", detail)
    msg = err.getvalue()
    ok = rc == 2 and ("hydro: error:" in msg or "error: argument" in msg)
    named = any(n.lower() in msg.lower() for n in needles)
    return ("clear", detail) if ok and named else ("unclear", detail)


def run_subprocess(argv, needles, seconds=60.0, cwd=None):
    """Run `python -m hydro.cli argv` in a child process with a timeout (for inputs that could block the caller:
    FIFOs, devices); (outcome, detail)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([os.getcwd()] + sys.path))
    t0 = time.perf_counter()
    try:
        p = subprocess.run([sys.executable, "-m", "hydro.cli", *argv], capture_output=True, text=True,
                           timeout=seconds, env=env, cwd=cwd)
    except subprocess.TimeoutExpired:
        return "hang", f"{argv}: over {seconds:g} s"
    detail = f"{argv}: rc {p.returncode}, {time.perf_counter() - t0:.2f} s, stderr {p.stderr[-300:]!r}"
    if "Traceback" in p.stderr:
        return "traceback", detail
    if p.returncode == 0:
        return ("silent_nan", detail) if "nan" in p.stdout.lower().split(",") else ("accepted", detail)
    named = any(n.lower() in p.stderr.lower() for n in needles)
    return ("clear", detail) if p.returncode == 2 and named else ("unclear", detail)


def run_library(fn, needles, error_types, seconds=20.0, check=None):
    """Call fn() under a time bound: a refusal must be one of error_types naming the input; an accepted result
    must pass check(result) (finite values)."""
    try:
        with time_bound(seconds):
            result = fn()
    except _Timeout:
        return "hang", "over the time bound"
    except error_types as exc:
        named = any(n.lower() in str(exc).lower() for n in needles)
        return ("clear", str(exc)) if named else ("unclear", str(exc))
    except BaseException as exc:  # noqa: BLE001
        import traceback

        return "traceback", "".join(traceback.format_exception(exc))
    if check is not None and not check(result):
        return "silent_nan", "accepted with non-finite or out-of-range values"
    return "accepted", ""


# ---------------------------------------------------------------------------------------------------- tables
def synthetic_table(n_fn=1, n_chi=3, n_omega=6, n_beta=2, n_grid=32, seed=0) -> dict:
    """A small table that satisfies the schema (hydro.tables.validate): plausible, smooth arrays for a 100 m ship,
    not solver output - for the loading and validation paths only (no memory fit is run on it)."""
    from hydro.tables.table import FORMAT, FORMAT_VERSION

    rng = np.random.default_rng(seed)
    g, lpp, rho, mass, vol = 9.81, 100.0, 1025.0, 2.5e6, 2.5e6 / 1025.0
    omega = np.linspace(0.4, 1.4, n_omega)
    chi = np.linspace(0.0, 180.0, n_chi)
    fn = np.linspace(0.1, 0.2, n_fn)
    U = fn * math.sqrt(g * lpp)
    beta = np.linspace(-5.0, 5.0, n_beta)
    we = omega[None, None] + (omega**2 / g)[None, None] * U[:, None, None] * np.cos(np.radians(chi))[None, :, None]
    M = np.diag([mass, mass, mass * 4.0**2, mass * 25.0**2, mass * 25.0**2])
    C = np.diag([0.0, rho * g * 1500.0, rho * g * vol * 1.0, rho * g * 1e6, 0.0])
    pts = (n_fn, n_chi, n_omega)

    def diag_block(shape, scale):
        a = np.zeros(shape + (5, 5))
        idx = np.arange(5)
        a[..., idx, idx] = scale * (1.0 + rng.random(shape + (5,)))
        return a

    def cplx(shape):
        return rng.normal(size=shape) + 1j * rng.normal(size=shape)

    grid = np.geomspace(0.05, 3.0, n_grid)
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, "hydro_version": "test",
            "ship": {"name": "synthetic", "lpp": lpp, "beam": 15.0, "draft": 5.0, "mass": mass, "xg": 0.0, "kg": 5.0,
                     "gm": 1.0, "kxx_used": 4.0, "kyy": 25.0, "kzz": 25.0, "rho": rho, "g": g, "volume": vol,
                     "lcb": 0.0, "origin_from_midship": 0.0}}
    bv = np.zeros(pts + (5, 5))
    bv[..., 2, 2] = 1e5
    return dict(omega=omega, lambda_over_l=2 * math.pi * g / omega**2 / lpp, chi_deg=chi, fn=fn, speed=U,
                beta0_deg=beta, omega_e0=we, A1=diag_block(pts, 1e6), B1=diag_block(pts, 1e5),
                A_tau=rng.normal(size=pts + (5, 5)) * 1e4, B_tau=rng.normal(size=pts + (5, 5)) * 1e3, B_visc=bv,
                F1=cplx(pts + (5,)), F1_fk=cplx(pts + (5,)), F_tau=cplx(pts + (5,)), xi1=cplx(pts + (5,)),
                xi_tau=cplx(pts + (5,)),
                xi=cplx((n_fn, n_beta, n_chi, n_omega, 5)), M=M, C=C, omega_grid=grid,
                A_grid=diag_block((n_fn, n_grid), 1e6), B_grid=diag_block((n_fn, n_grid), 1e5),
                A_inf=diag_block((n_fn,), 1e6),
                Z_current_grid=cplx((n_fn, n_grid, 5, 5)), metadata=np.array(json.dumps(meta)))


def _mutate_member(rng, d, name):
    """One random corruption of one member; returns a label."""
    a = np.asarray(d[name])
    kind = rng.choice(["nan", "inf", "bool", "str", "object", "drop_axis", "add_axis", "shorter", "negate", "zero",
                       "scale", "reverse", "delete", "scalar", "complex_in_real"])
    if kind == "nan" and a.dtype.kind in "fc" and a.size:
        a = a.copy(); a.flat[rng.integers(a.size)] = np.nan
    elif kind == "inf" and a.dtype.kind in "fc" and a.size:
        a = a.copy(); a.flat[rng.integers(a.size)] = np.inf
    elif kind == "bool":
        a = a != 0
    elif kind == "str":
        a = a.astype(str)
    elif kind == "object":
        a = a.astype(object)
    elif kind == "drop_axis" and a.ndim:
        a = a[..., 0]
    elif kind == "add_axis":
        a = a[None]
    elif kind == "shorter" and a.ndim and a.shape[-1] > 1:
        a = a[..., :-1]
    elif kind == "negate":
        a = -a
    elif kind == "zero":
        a = np.zeros_like(a)
    elif kind == "scale":
        a = a * 1e6
    elif kind == "reverse" and a.ndim:
        a = a[::-1].copy()
    elif kind == "delete":
        del d[name]
        return f"{name}:{kind}"
    elif kind == "scalar":
        a = np.array(1.0)
    elif kind == "complex_in_real" and a.dtype.kind == "f":
        a = a + 1j
    else:
        a = a * -1.0 if a.dtype.kind in "fc" else a
        kind = "negate"
    d[name] = a
    return f"{name}:{kind}"


def _mutate_metadata(rng, d):
    meta = json.loads(str(d["metadata"]))
    kind = rng.choice(["list", "number", "invalid", "no_ship", "ship_list", "key_str", "key_nan", "key_neg",
                       "key_bool", "no_format", "version", "name_num", "huge_g", "mass_mismatch"])
    key = rng.choice(["lpp", "beam", "draft", "mass", "g", "rho", "volume"])
    if kind == "list":
        text = "[1, 2, 3]"
    elif kind == "number":
        text = "42"
    elif kind == "invalid":
        text = '{"format": '
    else:
        ship = meta["ship"]
        if kind == "no_ship":
            del meta["ship"]
        elif kind == "ship_list":
            meta["ship"] = [1, 2]
        elif kind == "key_str":
            ship[key] = "12"
        elif kind == "key_nan":
            ship[key] = float("nan")
        elif kind == "key_neg":
            ship[key] = -abs(ship[key])
        elif kind == "key_bool":
            ship[key] = True
        elif kind == "no_format":
            del meta["format"]
        elif kind == "version":
            meta["format_version"] = 99
        elif kind == "name_num":
            ship["name"] = 7
        elif kind == "huge_g":
            ship["g"] = 1e6
        elif kind == "mass_mismatch":
            ship["mass"] = ship["mass"] * 3.0
        text = json.dumps(meta)
    d["metadata"] = np.array(text)
    return f"metadata:{kind}" + (f":{key}" if kind.startswith("key") else "")


def table_cases(rng, n, tmpdir):
    """n (label, path, needles) of corrupted table files (members, metadata, bytes, sizes)."""
    base = synthetic_table()
    cases = []
    for k in range(n):
        d = {kk: vv.copy() for kk, vv in base.items()}
        p = os.path.join(tmpdir, f"table_{k}.npz")
        r = rng.random()
        if r < 0.55:
            name = str(rng.choice([m for m in d if m != "metadata"]))
            label = _mutate_member(rng, d, name)
            needles = [name]
        elif r < 0.8:
            label = _mutate_metadata(rng, d)
            needles = ["metadata", "ship", "format", "M'"]
        elif r < 0.85:
            d["junk"] = np.zeros(int(rng.integers(3, 6)) * 1_000_000)  # 24-40 MB of zeros, ~40 kB compressed
            label, needles = "extra big member", ["junk", "not part of the format"]
        else:
            label, needles = "bytes", [p]
        saver = np.savez_compressed if label == "extra big member" else np.savez
        try:
            saver(p, **d)
        except Exception:  # noqa: BLE001 - an unsavable mutation: write the raw repr instead
            with open(p, "w") as fh:
                fh.write(repr(label))
        if label == "bytes":
            blob = bytearray(open(p, "rb").read())
            how = rng.choice(["truncate", "flip", "random", "empty", "text"])
            if how == "truncate":
                blob = blob[: int(rng.integers(0, len(blob)))]
            elif how == "flip":
                for _ in range(int(rng.integers(1, 50))):
                    blob[int(rng.integers(len(blob)))] ^= 1 << int(rng.integers(8))
            elif how == "random":
                blob = bytearray(rng.integers(0, 256, int(rng.integers(1, 5000)), dtype=np.uint8).tobytes())
            elif how == "empty":
                blob = bytearray()
            else:
                blob = bytearray(b"omega,chi\n1,2\n")
            with open(p, "wb") as fh:
                fh.write(bytes(blob))
            label = f"bytes:{how}"
        cases.append((label, p, needles + ["table file"]))
    return cases


# ---------------------------------------------------------------------------------------------------- contours
def contour_cases(rng, n):
    """n (label, csv text, expect_error) of contour files: degenerate, spiky, self-intersecting, non-numeric,
    oversized, above the waterline, and some valid ones."""
    out = []
    for k in range(n):
        kind = rng.choice(["valid", "spike", "thin", "self_cross", "nan", "above", "few", "text", "huge", "empty",
                           "duplicates", "tiny_area", "scaled"])
        T, b = float(rng.uniform(0.5, 10)), float(rng.uniform(0.5, 10))
        if kind in ("valid", "scaled"):
            th = np.linspace(0, np.pi / 2, int(rng.integers(5, 60)))
            s = 10.0 ** rng.uniform(-3, 3) if kind == "scaled" else 1.0
            pts = np.c_[b * np.sin(th), T * np.cos(th)] * s
        elif kind == "spike":
            w = 10.0 ** rng.uniform(-15, -4) * T
            pts = np.array([[0, T * (1 + rng.uniform(0.1, 1))], [w, T], [b, T], [b, 0]])
        elif kind == "thin":
            w = 10.0 ** rng.uniform(-15, -4) * T
            pts = np.array([[0, T], [w, T], [w, 0]])
        elif kind == "self_cross":
            pts = np.array([[0, T], [b, 0.3 * T], [0.2 * b, 0.6 * T], [b, 0.9 * T], [1.2 * b, 0]])
        elif kind == "nan":
            pts = np.array([[0, T], [np.nan, 0.5 * T], [b, 0]])
        elif kind == "above":
            pts = np.array([[0, T], [b, -T], [b, 0]])
        elif kind == "few":
            pts = np.array([[0, T], [b, 0]])
        elif kind == "duplicates":
            pts = np.array([[0, T]] * 5 + [[b, 0]] * 5)
        elif kind == "tiny_area":
            pts = np.array([[0, T], [1e-9 * T, 0.5 * T], [2e-9 * T, 0]])
        elif kind == "huge":
            th = np.linspace(0, np.pi / 2, 25_000)
            pts = np.c_[b * np.sin(th), T * np.cos(th)]
        else:
            pts = np.zeros((0, 2))
        if kind == "text":
            text = "y,z\n0,abc\n1,0\n"
        else:
            text = "y,z\n" + "".join(f"{float(y)!r},{float(z)!r}\n" for y, z in pts)
        out.append((f"contour:{kind}:{k}", text, kind not in ("valid", "scaled")))
    return out


# ---------------------------------------------------------------------------------------------------- ship files
SHIP_KEYS = [("", "lpp"), ("", "draft"), ("", "beam"), ("", "rho"), ("", "g"), ("loading", "mass"),
             ("loading", "xg"), ("loading", "KG"), ("loading", "roll_period"), ("loading", "kyy_over_lpp"),
             ("loading", "kzz_over_lpp"), ("bilge_keels", "width"), ("bilge_keels", "x_start"),
             ("bilge_keels", "x_end")]
SHIP_BAD = ["nan", "inf", "-inf", "1e300", "-1e300", "-3.0", "0.0", "1e-300", '"abc"', "true", "[1, 2]", "1e6",
            "{a = 1}", '""']


def ship_text(offsets_path: str) -> str:
    """A valid ship file of the built-in S-175 offsets (hydro/data/s175.toml's values)."""
    return f"""name = "fuzz ship"
offsets = {json.dumps(offsets_path)}
lpp = 175.0
draft = 9.5
beam = 25.4
rho = 1025.0
g = 9.81

[loading]
mass = 24801000.0
xg = -2.55
KG = 9.52
roll_period = 17.2
kyy_over_lpp = 0.24
kzz_over_lpp = 0.24

[bilge_keels]
width = 0.45
x_start = -35.0
x_end = 35.0
"""


def ship_cases(rng, n, offsets_path):
    """n (label, toml text, key) of ship files with one key set to a bad value, removed, or an unknown key added."""
    import re

    base = ship_text(offsets_path)
    out = []
    for k in range(n):
        table, key = SHIP_KEYS[int(rng.integers(len(SHIP_KEYS)))]
        how = rng.choice(["value"] * 8 + ["missing", "unknown", "garbage"])
        text = base
        if how == "value":
            v = SHIP_BAD[int(rng.integers(len(SHIP_BAD)))]
            text = re.sub(rf"^{key} = .*$", f"{key} = {v}", text, count=1, flags=re.M)
            label = f"ship:{key}={v}"
        elif how == "missing":
            text = re.sub(rf"^{key} = .*\n", "", text, count=1, flags=re.M)
            label = f"ship:{key} missing"
        elif how == "unknown":
            text = text.replace("[loading]\n", "[loading]\nballast = 3.0\n")
            label, key = "ship:unknown key", "ballast"
        else:
            text = text[: int(rng.integers(10, len(text)))] + "\x00\x01 = = ["
            label, key = "ship:garbage", "toml"
        out.append((label, text, key))
    return out

"""The table-file schema: what a `.npz` table must hold, checked before and after its arrays are loaded.

A table file is read in three guarded steps (docs/robustness.md):

1. the file: a regular file (a FIFO or a device such as /dev/zero is refused before it is opened), at most
   hydro.limits.MAX_TABLE_FILE_BYTES, read once with that bound;
2. the zip directory and the `.npy` headers, before any array is loaded: every member a `.npy` array of a plain
   numeric (or, for `metadata`, text) dtype - never an object array, which would need pickle - of exactly the
   shape the coordinates imply, and no member larger than its header says; unknown members may not outweigh the
   table itself;
3. the loaded arrays: finite values; the metadata a JSON object with the keys the library reads; and physical
   sanity: strictly increasing positive frequencies, lambda/L, speeds and encounter frequencies consistent with
   the frequencies, the ship's length and the Froude numbers, drift angles within the first-order range, a
   symmetric positive-definite mass matrix whose sway entry is the ship's mass, a symmetric restoring matrix
   with positive heave, roll and pitch stiffness, non-negative diagonal damping (radiation and viscous) and
   infinite-frequency added mass.

Every failure raises TableError naming the file, the member and the rule.
"""

from __future__ import annotations

import io
import json
import math
import os
import stat
import zipfile

import numpy as np

from hydro import limits

#: dimensions of every array member, in the coordinate names of the format
SHAPES = {
    "omega": ("omega",), "lambda_over_l": ("omega",), "chi_deg": ("chi",), "fn": ("fn",), "speed": ("fn",),
    "beta0_deg": ("beta",), "omega_e0": ("fn", "chi", "omega"),
    "A1": ("fn", "chi", "omega", 5, 5), "B1": ("fn", "chi", "omega", 5, 5), "A_tau": ("fn", "chi", "omega", 5, 5),
    "B_tau": ("fn", "chi", "omega", 5, 5), "B_visc": ("fn", "chi", "omega", 5, 5),
    "F1": ("fn", "chi", "omega", 5), "F_tau": ("fn", "chi", "omega", 5), "xi1": ("fn", "chi", "omega", 5),
    "xi_tau": ("fn", "chi", "omega", 5), "xi": ("fn", "beta", "chi", "omega", 5),
    "M": (5, 5), "C": (5, 5), "omega_grid": ("grid",), "A_grid": ("fn", "grid", 5, 5),
    "B_grid": ("fn", "grid", 5, 5), "A_inf": ("fn", 5, 5), "Z_current_grid": ("fn", "grid", 5, 5),
}
#: optional members (tables written before them have none), checked like the others when present
OPTIONAL_SHAPES = {"B_visc_grid": ("fn", "grid", 5, 5), "F1_fk": ("fn", "chi", "omega", 5)}
#: members a table must hold from a format version on (older versions may lack them)
REQUIRED_FROM_VERSION = {"F1_fk": 2}
ALL_SHAPES = {**SHAPES, **OPTIONAL_SHAPES}
COMPLEX = {"F1", "F1_fk", "F_tau", "xi1", "xi_tau", "xi", "Z_current_grid"}
#: the coordinate each dimension name is read from
COORDINATES = {"omega": "omega", "chi": "chi_deg", "fn": "fn", "beta": "beta0_deg", "grid": "omega_grid"}
#: keys of metadata["ship"] the library reads, all positive numbers except the name
SHIP_KEYS = ("lpp", "beam", "draft", "mass", "g", "rho", "volume")
MAX_METADATA_CHARS = 1 << 20
#: fewest section-grid frequencies: the memory fit's high-frequency tail uses the last 12 (N_TAIL of
#: hydro.timedomain.memory.defaults) and needs at least twice as many
MIN_GRID_POINTS = 24
MAX_FROUDE = 0.6
MAX_DRIFT_DEG = 20.0
_NPY_HEADER_MAX = 1 << 17     # a .npy header is at most 64 KiB (version 1) ... 4 GiB (version 2); ours are tiny
_REL = 1e-6                   # relative tolerance of the consistency checks (the builder computes them exactly)


class TableError(ValueError):
    """A table file that is missing, corrupt or incompatible; the message names the file and the problem."""


def _err(path, msg):
    return TableError(f"table file {path!r}: {msg}")


# ---------------------------------------------------------------------- 1. the file
def read_table_file(path, max_bytes: int | None = None) -> bytes:
    """The bytes of a table file: a regular file of at most max_bytes (default limits.MAX_TABLE_FILE_BYTES),
    checked with stat before it is opened (opening a FIFO would block) and read with that bound."""
    max_bytes = limits.MAX_TABLE_FILE_BYTES if max_bytes is None else int(max_bytes)
    if not isinstance(path, (str, os.PathLike)):
        raise TableError(f"table file must be a path, got {type(path).__name__}")
    path = os.fspath(path)
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise TableError(f"table file {path!r} does not exist") from None
    except OSError as exc:
        raise _err(path, exc.strerror or str(exc)) from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a directory" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode)
                else "a device" if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else "not a regular file")
        raise _err(path, f"is {kind}, not a regular file")
    if st.st_size > max_bytes:
        raise _err(path, f"is {st.st_size / 1024**2:.1f} MiB, larger than the limit of {max_bytes / 1024**2:.0f} MiB "
                         "(hydro.limits.MAX_TABLE_FILE_BYTES)")
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
        with os.fdopen(fd, "rb") as fh:
            if not stat.S_ISREG(os.fstat(fh.fileno()).st_mode):  # replaced between stat and open
                raise _err(path, "is not a regular file")
            blob = fh.read(st.st_size)  # the size stat reported (a read of max_bytes would allocate max_bytes)
            if fh.read(1):
                raise _err(path, "changed while it was read")
    except OSError as exc:
        raise _err(path, exc.strerror or str(exc)) from None
    return blob


# ---------------------------------------------------------------------- 2. the zip directory and .npy headers
def _npy_header(zf, info, path, member):
    """(shape, dtype, header_bytes) of a .npy member, read from its first bytes only."""
    try:
        with zf.open(info) as fp:
            version = np.lib.format.read_magic(fp)
            if version == (1, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_1_0(fp, max_header_size=_NPY_HEADER_MAX)
            elif version == (2, 0):
                shape, fortran, dtype = np.lib.format.read_array_header_2_0(fp, max_header_size=_NPY_HEADER_MAX)
            else:
                raise ValueError(f".npy format version {version} is not supported")
            header_bytes = fp.tell()
    except (ValueError, OSError, EOFError, SyntaxError, zipfile.BadZipFile, NotImplementedError) as exc:
        raise _err(path, f"member {member!r} is not a valid .npy array ({exc})") from None
    return tuple(int(s) for s in shape), np.dtype(dtype), header_bytes


def _check_dtype(path, member, dtype, shape):
    if dtype.hasobject or dtype.fields is not None:
        raise _err(path, f"member {member!r} has dtype {dtype} (object or structured arrays are not allowed: "
                         "a table holds numbers only)")
    if member == "metadata":
        if dtype.kind != "U" or shape != ():
            raise _err(path, f"member 'metadata' must be a text scalar (a JSON string), got dtype {dtype}, shape "
                             f"{shape}")
        if dtype.itemsize // 4 > MAX_METADATA_CHARS:
            raise _err(path, f"member 'metadata' has {dtype.itemsize // 4} characters, more than {MAX_METADATA_CHARS}")
        return
    allowed = "fiuc" if member in COMPLEX else "fiu"
    if member in ALL_SHAPES and dtype.kind not in allowed:
        want = "complex or real numbers" if member in COMPLEX else "real numbers"
        raise _err(path, f"member {member!r} has dtype {dtype} ({'bool' if dtype.kind == 'b' else dtype.kind}); "
                         f"expected {want}")
    if member not in ALL_SHAPES and dtype.kind not in "fiucbU":
        raise _err(path, f"member {member!r} has dtype {dtype}, not a numeric array")


def _directory(blob, path):
    if not blob.startswith(b"PK"):
        raise _err(path, "is not a table file (an .npz zip archive written by hydro tables); its first bytes are "
                         f"{blob[:8]!r}")
    try:
        zf = zipfile.ZipFile(io.BytesIO(blob))
        infos = zf.infolist()
    except (zipfile.BadZipFile, zipfile.LargeZipFile, ValueError, OSError, EOFError) as exc:
        raise _err(path, f"is not a valid .npz (zip) archive ({exc})") from None
    members = {}
    for info in infos:
        if not info.filename.endswith(".npy") or info.is_dir():
            raise _err(path, f"member {info.filename!r} is not a .npy array")
        name = info.filename[:-4]
        if name in members:
            raise _err(path, f"member {name!r} appears twice")
        members[name] = info
    return zf, members


def _expected_shape(member, dims):
    return tuple(d if isinstance(d, int) else dims[d] for d in ALL_SHAPES[member])


def parse_table(blob: bytes, path: str = "<bytes>") -> tuple[dict, dict]:
    """(arrays, metadata) of the bytes of a table file, schema-checked (steps 2 and 3 of the module docstring)."""
    zf, members = _directory(blob, path)
    missing = [k for k in list(SHAPES) + ["metadata"] if k not in members]
    if missing:
        raise _err(path, f"missing arrays {missing}")
    headers = {}
    for name, info in members.items():
        shape, dtype, hb = _npy_header(zf, info, path, name)
        _check_dtype(path, name, dtype, shape)
        headers[name] = (shape, dtype, hb)
    # the coordinates fix every other shape
    dims = {}
    for dim, coord in COORDINATES.items():
        shape = headers[coord][0]
        cap = limits.MAX_GRID_POINTS if dim == "grid" else limits.MAX_LIST_VALUES
        least = MIN_GRID_POINTS if dim == "grid" else 1
        if len(shape) != 1 or not least <= shape[0] <= cap:
            raise _err(path, f"member {coord!r} must be a list of {least} to {cap} values, got shape {shape}")
        dims[dim] = shape[0]
    known_bytes = extra_bytes = 0
    for name, (shape, dtype, hb) in headers.items():
        data_bytes = math.prod(shape) * dtype.itemsize
        if name in ALL_SHAPES:
            want = _expected_shape(name, dims)
            if shape != want:
                sizes = ", ".join(f"{d} = {dims[d]}" for d in ALL_SHAPES[name] if isinstance(d, str))
                raise _err(path, f"member {name!r} has shape {shape}; expected {want} ({sizes})")
            known_bytes += data_bytes
        elif name != "metadata":
            extra_bytes += data_bytes
        size = members[name].file_size
        if size < hb + data_bytes:
            raise _err(path, f"member {name!r} is truncated ({size} bytes for an array of {data_bytes} bytes)")
        if size > hb + data_bytes + 64:
            raise _err(path, f"member {name!r} holds {size} bytes, more than its header's {data_bytes} bytes")
    if known_bytes > limits.MAX_TABLE_BYTES:
        raise _err(path, f"its arrays take {known_bytes / 1024**3:.1f} GiB, more than the limit of "
                         f"{limits.MAX_TABLE_BYTES / 1024**3:.0f} GiB (hydro.limits.MAX_TABLE_BYTES)")
    if extra_bytes > max(16 * 1024**2, known_bytes):
        extra = sorted(n for n in headers if n not in ALL_SHAPES and n != "metadata")
        raise _err(path, f"members {extra} that are not part of the format take {extra_bytes / 1024**2:.1f} MiB, "
                         "more than the table itself")
    arrays = {}
    for name, info in members.items():
        try:
            with zf.open(info) as fp:
                arrays[name] = np.lib.format.read_array(fp, allow_pickle=False,
                                                        max_header_size=_NPY_HEADER_MAX)
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
            raise _err(path, f"member {name!r} cannot be read ({exc})") from None
    for name in ALL_SHAPES:
        if name in arrays:
            arrays[name] = arrays[name].astype(complex if name in COMPLEX else float)
    meta = check_tables(arrays, path)
    return arrays, meta


# ---------------------------------------------------------------------- 3. contents
def _metadata(d, path):
    raw = d["metadata"]
    if isinstance(raw, np.ndarray):
        if raw.shape != () or raw.dtype.kind not in "US":
            raise _err(path, f"member 'metadata' must be a JSON text, got an array of dtype {raw.dtype}, shape "
                             f"{raw.shape}")
        raw = raw.item()
    if not isinstance(raw, str):
        raise _err(path, f"member 'metadata' must be a JSON text, got {type(raw).__name__}")
    try:
        meta = json.loads(raw)
    except (ValueError, RecursionError) as exc:
        raise _err(path, f"member 'metadata' is not valid JSON ({exc})") from None
    if not isinstance(meta, dict):
        raise _err(path, f"member 'metadata' must be a JSON object, got a JSON {type(meta).__name__}")
    from hydro.tables.table import FORMAT, READABLE_FORMAT_VERSIONS

    if meta.get("format") != FORMAT:
        raise _err(path, f"not a {FORMAT} file (metadata 'format' = {meta.get('format')!r})")
    version = meta.get("format_version")
    if isinstance(version, bool) or version not in READABLE_FORMAT_VERSIONS:
        raise _err(path, f"format version {version!r} is not supported (this hydro reads versions "
                         f"{', '.join(map(str, READABLE_FORMAT_VERSIONS))})")
    ship = meta.get("ship")
    if not isinstance(ship, dict):
        raise _err(path, "metadata 'ship' is missing or not a JSON object (it holds the ship's name, lpp, beam, "
                         "draft, mass, g, rho, volume)")
    if not isinstance(ship.get("name"), str):
        raise _err(path, f"metadata 'ship.name' must be a string, got {ship.get('name')!r}")
    for key in SHIP_KEYS:
        v = ship.get(key)
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise _err(path, f"metadata 'ship.{key}' must be a positive finite number, got {v!r}")
    if not 9.7 <= ship["g"] <= 9.9:
        raise _err(path, f"metadata 'ship.g' = {ship['g']:g} m/s^2 is not the gravity of the Earth (9.7 .. 9.9)")
    return meta


def _close(a, b, scale):
    return np.abs(a - b) <= _REL * scale


def check_tables(d: dict, path: str = "<tables>") -> dict:
    """Check the arrays of a table (a dict as written by build_tables or read from a file); returns the metadata.
    Shapes, dtypes, finiteness, metadata, physical sanity (module docstring, step 3)."""
    missing = [k for k in list(SHAPES) + ["metadata"] if k not in d]
    if missing:
        raise _err(path, f"missing arrays {missing}")
    meta = _metadata(d, path)
    missing = [k for k, v in REQUIRED_FROM_VERSION.items() if meta["format_version"] >= v and k not in d]
    if missing:
        raise _err(path, f"missing arrays {missing} (required from format version "
                         f"{min(REQUIRED_FROM_VERSION[k] for k in missing)}; this file has version "
                         f"{meta['format_version']})")
    arrs = {}
    dims = {}
    for dim, coord in COORDINATES.items():
        a = np.asarray(d[coord])
        least = MIN_GRID_POINTS if dim == "grid" else 1
        if a.ndim != 1 or a.size < least:
            raise _err(path, f"member {coord!r} must be a list of {least} to ... values, got shape {a.shape}")
        dims[dim] = a.size
    for name in ALL_SHAPES:
        if name not in d:  # an optional member (the required ones were checked above)
            continue
        a = np.asarray(d[name])
        if a.dtype.kind not in ("fiuc" if name in COMPLEX else "fiu"):
            raise _err(path, f"member {name!r} has dtype {a.dtype}; expected "
                             f"{'complex or real' if name in COMPLEX else 'real'} numbers")
        want = _expected_shape(name, dims)
        if a.shape != want:
            raise _err(path, f"member {name!r} has shape {a.shape}; expected {want}")
        if not np.all(np.isfinite(a)):
            k = np.unravel_index(int(np.flatnonzero(~np.isfinite(a))[0]), a.shape)
            raise _err(path, f"member {name!r} contains NaN or inf (first at index {tuple(map(int, k))})")
        arrs[name] = a
    ship = meta["ship"]
    g, lpp = float(ship["g"]), float(ship["lpp"])
    for name in ("omega", "omega_grid"):
        w = arrs[name]
        if np.any(w <= 0):
            raise _err(path, f"member {name!r}: frequencies must be > 0, got {w[w <= 0][0]:g}")
        if np.any(np.diff(w) <= 0):
            k = int(np.flatnonzero(np.diff(w) <= 0)[0])
            raise _err(path, f"member {name!r}: frequencies must increase strictly, but {name}[{k + 1}] = "
                             f"{w[k + 1]:g} follows {w[k]:g}")
    w = arrs["omega"]
    lam = 2 * math.pi * g / w**2 / lpp
    if not np.all(_close(arrs["lambda_over_l"], lam, lam)):
        raise _err(path, "member 'lambda_over_l' does not equal 2 pi g / (omega^2 lpp) of 'omega' and the ship")
    fn = arrs["fn"]
    if np.any(np.abs(fn) > MAX_FROUDE):
        raise _err(path, f"member 'fn': Froude numbers must lie within +-{MAX_FROUDE} (strip theory), got "
                         f"{fn[np.abs(fn) > MAX_FROUDE][0]:g}")
    U = fn * math.sqrt(g * lpp)
    if not np.all(_close(arrs["speed"], U, math.sqrt(g * lpp))):
        raise _err(path, "member 'speed' does not equal fn sqrt(g lpp) of 'fn' and the ship")
    if np.any(np.abs(arrs["chi_deg"]) > 360):
        raise _err(path, "member 'chi_deg': wave directions must lie within -360 .. 360 deg")
    b = arrs["beta0_deg"]
    if np.any(np.abs(b) > MAX_DRIFT_DEG):
        raise _err(path, f"member 'beta0_deg': drift angles must lie within +-{MAX_DRIFT_DEG:g} deg (first-order "
                         f"theory), got {b[np.abs(b) > MAX_DRIFT_DEG][0]:g}")
    chi = np.radians(arrs["chi_deg"])
    we = w[None, None, :] + (w**2 / g)[None, None, :] * U[:, None, None] * np.cos(chi)[None, :, None]
    if not np.all(_close(arrs["omega_e0"], we, w.max())):
        raise _err(path, "member 'omega_e0' does not equal omega + (omega^2/g) U cos(chi) of the coordinates")
    M = arrs["M"]
    scale = np.abs(M).max()
    if scale == 0 or not np.allclose(M, M.T, rtol=0, atol=1e-9 * scale):
        raise _err(path, "member 'M' (the mass matrix) must be symmetric and non-zero")
    if np.min(np.linalg.eigvalsh(M)) <= 0:
        raise _err(path, "member 'M' (the mass matrix) is not positive definite")
    if not _close(M[0, 0], float(ship["mass"]), float(ship["mass"])):
        raise _err(path, f"member 'M': the sway entry M[0, 0] = {M[0, 0]:g} kg differs from the ship's mass "
                         f"{float(ship['mass']):g} kg (metadata 'ship.mass')")
    C = arrs["C"]
    cs = np.abs(C).max()
    if not np.allclose(C, C.T, rtol=0, atol=1e-9 * max(cs, 1e-300)):
        raise _err(path, "member 'C' (the restoring matrix) must be symmetric")
    for i, mode in ((1, "heave"), (2, "roll"), (3, "pitch")):
        if C[i, i] <= 0:
            raise _err(path, f"member 'C': the {mode} stiffness C[{i}, {i}] = {C[i, i]:g} must be positive (a "
                             "floating, stable ship)")
    for name in ("B1", "B_grid", "B_visc", "A_inf", "B_visc_grid"):
        if name not in arrs:
            continue
        diag = np.diagonal(arrs[name], axis1=-2, axis2=-1)
        dscale = np.abs(diag).max(axis=tuple(range(diag.ndim - 1)))
        bad = diag < -1e-9 * dscale
        if np.any(bad):
            k = np.unravel_index(int(np.flatnonzero(bad)[0]), diag.shape)
            what = "added mass" if name.startswith("A") else "damping"
            raise _err(path, f"member {name!r}: the diagonal {what} of mode {k[-1]} is negative "
                             f"({diag[k]:g} at index {tuple(map(int, k))}); it must be >= 0")
    return meta

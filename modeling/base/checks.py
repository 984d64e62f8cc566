"""Checks at the boundary: every file reader and option goes through these, in the style
of pytransform3d's ``check_*``. Each returns the cleaned value (a float64 array of the
expected shape, a plain number, a path inside its folder) or raises ``ValueError`` naming
where the value came from (``where``: the file and field), what was expected and what was
found. Messages never echo a file's contents beyond a short type or number.

- :func:`load_json`: a JSON file of bounded size and nesting (checked before parsing);
- :func:`check_number`, :func:`check_int`, :func:`check_bool`, :func:`check_str`:
  scalars of the right type (``true`` is not 1, ``"false"`` is not a bool);
- :func:`check_array`: a numeric array of a given shape, finite unless allowed;
- :func:`inside`: a relative path that stays inside its folder;
- :func:`load_npz`: an ``.npz`` whose members' dtypes and declared sizes are read from
  their headers before anything is decompressed;
- :func:`check_mesh`: triangles a simulator can be given (finite, bounded, a solid).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np

from graspsense.modeling.base import limits

__all__ = ["load_json", "check_size", "parse_json", "json_depth", "check_number", "check_int",
           "check_bool", "check_str", "check_array", "inside", "load_npz", "check_mesh"]

_STRING = re.compile(rb'"(?:[^"\\]|\\.)*"', re.S)


def json_depth(raw: bytes) -> int:
    """The deepest nesting of ``[`` and ``{`` in the JSON text ``raw`` (strings ignored)."""
    b = np.frombuffer(_STRING.sub(b'""', raw), dtype=np.uint8)
    step = np.isin(b, (91, 123)).astype(np.int64) - np.isin(b, (93, 125))
    return int(np.cumsum(step).max(initial=0))


def parse_json(raw: bytes | str, where: str, max_depth: int = limits.JSON_DEPTH):
    """Parse JSON text whose nesting is at most ``max_depth``.

    Raises
    ------
    ValueError
        ``{where}: not valid JSON (...)``, ``not UTF-8 text``, or ``nested N deep,
        deeper than the limit of M``.
    """
    if isinstance(raw, str):
        raw = raw.encode("utf-8", "surrogatepass")
    depth = json_depth(raw)
    if depth > max_depth:
        raise ValueError(f"{where}: nested {depth} deep, deeper than the limit of {max_depth} "
                         "(graspsense.modeling.base.limits.JSON_DEPTH)")
    try:
        return json.loads(raw.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ValueError(f"{where}: not valid JSON: not UTF-8 text") from exc
    except json.JSONDecodeError as exc:
        raise ValueError(f"{where}: not valid JSON ({exc.msg})") from exc
    except RecursionError as exc:  # pragma: no cover - the depth check comes first
        raise ValueError(f"{where}: nested too deeply") from exc


def check_size(path, max_bytes: int, where: str) -> int:
    """Refuse the file ``path`` when it is larger than ``max_bytes``, before it is read;
    returns its size in bytes.

    Raises
    ------
    ValueError
        ``{where} is N bytes, over the limit of M (graspsense.modeling.base.limits)``.
    """
    size = Path(path).stat().st_size
    if size > max_bytes:
        raise ValueError(f"{where} is {size} bytes, over the limit of {max_bytes} "
                         "(graspsense.modeling.base.limits)")
    return size


def load_json(path, what: str = "JSON", max_bytes: int = limits.JSON_BYTES,
              max_depth: int = limits.JSON_DEPTH):
    """Read and parse the JSON file ``path``, refusing one over ``max_bytes`` (before it
    is read) or nested deeper than ``max_depth``.

    Raises
    ------
    ValueError
        ``cannot read {what} file {path}: ...``, ``{what} file {path} is N bytes, over the
        limit of M``, or what :func:`parse_json` raises.
    """
    p = Path(path)
    try:
        if not p.is_file():
            raise ValueError(f"cannot read {what} file {p}: not a regular file" if p.exists()
                             else f"cannot read {what} file {p}: no such file")
        check_size(p, max_bytes, f"{what} file {p}")
        raw = p.read_bytes()
    except OSError as exc:
        raise ValueError(f"cannot read {what} file {p}: {exc.strerror}") from exc
    return parse_json(raw, f"{what} file {p}", max_depth)


def _kind(v) -> str:
    return "null" if v is None else type(v).__name__


def check_number(v, where: str, lo: float = -np.inf, hi: float = np.inf,
                 finite: bool = True) -> float:
    """A real number (int or float, not bool) in ``[lo, hi]``, as float.

    Raises
    ------
    ValueError
        ``{where}: expected a number, got str`` / ``expected a finite number, got nan`` /
        ``expected a number in [lo, hi], got x``.
    """
    if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
        raise ValueError(f"{where}: expected a number, got {_kind(v)}")
    try:
        x = float(v)
    except OverflowError as exc:
        raise ValueError(f"{where}: expected a number in [{lo:g}, {hi:g}], got an integer "
                         "too large for a float") from exc
    if finite and not np.isfinite(x):
        raise ValueError(f"{where}: expected a finite number, got {x}")
    if not lo <= x <= hi and not np.isnan(x):
        raise ValueError(f"{where}: expected a number in [{lo:g}, {hi:g}], got {x:g}")
    return x


def check_int(v, where: str, lo: int | None = None, hi: int | None = None) -> int:
    """A whole number (an int, or a float with no fraction; not bool) in ``[lo, hi]``."""
    if isinstance(v, bool) or not isinstance(v, int | float | np.integer | np.floating):
        raise ValueError(f"{where}: expected a whole number, got {_kind(v)}")
    if isinstance(v, float | np.floating) and not (np.isfinite(v) and float(v).is_integer()):
        raise ValueError(f"{where}: expected a whole number, got {v}")
    k = int(v)
    if (lo is not None and k < lo) or (hi is not None and k > hi):
        raise ValueError(f"{where}: expected a whole number in [{lo}, {hi}], got {k}")
    return k


def check_bool(v, where: str) -> bool:
    """A JSON boolean (``true``/``false``; not ``"false"``, not 0)."""
    if not isinstance(v, bool | np.bool_):
        raise ValueError(f"{where}: expected true or false, got {_kind(v)}")
    return bool(v)


def check_str(v, where: str, max_len: int = 4096) -> str:
    """A string of at most ``max_len`` characters."""
    if not isinstance(v, str):
        raise ValueError(f"{where}: expected a string, got {_kind(v)}")
    if len(v) > max_len:
        raise ValueError(f"{where}: expected a string of at most {max_len} characters, "
                         f"got {len(v)}")
    return v


def _holds_bool(v) -> bool:
    """Whether nested lists ``v`` (parsed JSON) hold a bool anywhere: JSON's ``true`` is
    not the number 1."""
    if isinstance(v, list | tuple):
        flat = []
        stack = [v]
        while stack:
            x = stack.pop()
            if isinstance(x, list | tuple):
                stack.extend(x)
            else:
                flat.append(x)
        return any(isinstance(x, bool) for x in flat)
    return False


def check_array(v, where: str, shape: tuple, finite: bool = True,
                max_rows: int | None = None) -> np.ndarray:
    """A real numeric array of ``shape`` (``None`` for any length on that axis), as
    float64 (a new array).

    Parameters
    ----------
    v : array_like
        Nested lists of numbers, or an array of a bool, integer or float dtype (float16
        included; complex, strings and objects refused).
    shape : tuple of int or None
    finite : bool
        Refuse NaN and infinities.
    max_rows : int, optional
        Refuse a first axis longer than this.

    Raises
    ------
    ValueError
        ``{where}: expected an array of shape (n, 3), got (4, 2)``, ``... of real numbers,
        got complex128``, ``... finite values, got nan``.
    """
    want = "(" + ", ".join("n" if s is None else str(s) for s in shape) + \
        ("," if len(shape) == 1 else "") + ")"
    if isinstance(v, np.ndarray):
        a = v
    else:
        if _holds_bool(v):  # JSON's true inside numbers would become 1
            raise ValueError(f"{where}: expected an array of numbers, got true or false in it")
        try:
            a = np.asarray(v)
        except (ValueError, TypeError, OverflowError) as exc:
            raise ValueError(f"{where}: expected an array of shape {want}, got a ragged or "
                             "non-numeric value") from exc
    if a.dtype.kind not in "biuf":
        raise ValueError(f"{where}: expected an array of real numbers, got dtype {a.dtype}")
    if a.ndim != len(shape) or any(s is not None and s != n for s, n in zip(shape, a.shape,
                                                                          strict=False)):
        raise ValueError(f"{where}: expected an array of shape {want}, got {a.shape}")
    if max_rows is not None and a.ndim and len(a) > max_rows:
        raise ValueError(f"{where}: expected at most {max_rows} rows, got {len(a)}")
    with np.errstate(over="ignore"):
        out = a.astype(np.float64)
    if finite and not np.isfinite(out).all():
        bad = out[~np.isfinite(out)].flat[0]
        raise ValueError(f"{where}: expected finite values, got {bad}")
    return out


def inside(base, rel, where: str) -> Path:
    """``base / rel`` for a relative path ``rel`` that stays inside the folder ``base``
    (after ``..`` and symbolic links are resolved).

    Raises
    ------
    ValueError
        ``{where}: expected a path inside {base}, got an absolute path`` / ``a path that
        leads out of it`` / ``expected a string``.
    """
    rel = check_str(rel, where)
    if not rel or "\x00" in rel:
        raise ValueError(f"{where}: expected a file name inside {base}, got an empty or "
                         "invalid name")
    if Path(rel).is_absolute() or re.match(r"^[A-Za-z]:[\\/]", rel):
        raise ValueError(f"{where}: expected a path inside {base}, got an absolute path")
    b = Path(base).resolve()
    p = (b / rel).resolve()
    if p != b and b not in p.parents:
        raise ValueError(f"{where}: expected a path inside {base}, got one that leads out "
                         "of it")
    return Path(base) / rel


def load_npz(path, what: str = "array file", max_bytes: int = limits.NPZ_BYTES) -> dict:
    """The arrays of the ``.npz`` file ``path``, each member's header (dtype, shape) read
    and checked before it is decompressed: numeric or bool dtypes only (no pickles), and
    a declared size (and the zip's own uncompressed size) of at most ``max_bytes`` each.

    Returns
    -------
    dict of str to numpy.ndarray

    Raises
    ------
    ValueError
        ``cannot read {what} {path}: not an .npz (zip) file`` / ``truncated or corrupt`` /
        ``member 'x' declares shape (...) (N bytes), over the limit of M`` / ``member 'x'
        has dtype object``.
    """
    import struct
    import zipfile
    import zlib

    # what the zip reader raises on damaged bytes (found by fuzzing: flipped header bits
    # give NotImplementedError for an "unsupported" compression or version)
    broken = (zipfile.BadZipFile, OSError, EOFError, KeyError, TypeError, UnicodeDecodeError,
              NotImplementedError, zlib.error, struct.error, RuntimeError, OverflowError)
    p = Path(path)
    head = f"cannot read {what} {p}"
    try:
        zf = zipfile.ZipFile(p)
    except FileNotFoundError as exc:
        raise ValueError(f"{head}: no such file") from exc
    except broken as exc:
        raise ValueError(f"{head}: not an .npz (zip) file, or truncated") from exc
    out = {}
    with zf:
        for info in zf.infolist():
            name = info.filename[:-4] if info.filename.endswith(".npy") else info.filename
            if info.file_size > max_bytes:
                raise ValueError(f"{head}: member '{name}' is {info.file_size} bytes "
                                 f"uncompressed, over the limit of {max_bytes} "
                                 "(graspsense.modeling.base.limits.NPZ_BYTES)")
            try:
                with zf.open(info) as fh:
                    fmt = np.lib.format
                    version = fmt.read_magic(fh)
                    read = (fmt.read_array_header_1_0 if version == (1, 0)
                            else fmt.read_array_header_2_0)
                    shape, _, dtype = read(fh, max_header_size=100_000)
                    if dtype.hasobject or dtype.kind not in "biufc":
                        raise ValueError(f"{head}: member '{name}' has dtype {dtype}; "
                                         "expected numbers")
                    n = int(np.prod(shape, dtype=object)) * dtype.itemsize
                    if n > max_bytes:
                        raise ValueError(f"{head}: member '{name}' declares shape {shape} "
                                         f"({n} bytes), over the limit of {max_bytes}")
                    if n > info.file_size:
                        raise ValueError(f"{head}: member '{name}' declares shape {shape} "
                                         f"but holds fewer bytes: truncated")
                with zf.open(info) as fh:
                    out[name] = np.lib.format.read_array(fh, allow_pickle=False)
            except ValueError as exc:
                if str(exc).startswith(head):
                    raise
                raise ValueError(f"{head}: member '{name}' is corrupt ({exc})") from exc
            except broken as exc:
                raise ValueError(f"{head}: member '{name}' is truncated or corrupt") from exc
    return out


def check_mesh(tris, where: str, allow_shell: bool = False,
               max_faces: int = limits.MESH_FACES, metres: bool = True) -> np.ndarray:
    """A triangle mesh fit to give a simulator: finite, at most ``max_faces`` triangles,
    its zero-area triangles dropped (at least 4 left), a largest extent of
    :data:`~graspsense.modeling.base.limits.MESH_EXTENT_M`, and an enclosed volume of at
    least 1e-4 of its bounding box's (a closed solid; a flat or open sheet only with
    ``allow_shell``).

    Parameters
    ----------
    tris : array_like, shape (n, 3, 3)
        Triangles, m.
    metres : bool
        Check the extent (False for a mesh that is scaled to size after this).

    Returns
    -------
    ndarray, shape (m, 3, 3), float64
        The triangles with positive area.

    Raises
    ------
    ValueError
        ``{where}: ...`` naming the first test it fails.
    """
    t = check_array(tris, where, (None, 3, 3), finite=False)
    if len(t) > max_faces:
        raise ValueError(f"{where}: {len(t)} triangles, over the limit of {max_faces} "
                         "(graspsense.modeling.base.limits.MESH_FACES)")
    if not np.isfinite(t).all():
        raise ValueError(f"{where}: non-finite vertices")
    area2 = np.linalg.norm(np.cross(t[:, 1] - t[:, 0], t[:, 2] - t[:, 0]), axis=1)
    ext = np.ptp(t.reshape(-1, 3), axis=0) if len(t) else np.zeros(3)
    t = t[area2 > 1e-12 * max(float(ext.max()), 1e-300) ** 2]
    if len(t) < 4:
        raise ValueError(f"{where}: {len(t)} triangles of non-zero area; a solid needs at "
                         "least 4")
    lo, hi = limits.MESH_EXTENT_M
    if metres and not lo <= ext.max() <= hi:
        raise ValueError(f"{where}: largest extent {ext.max():.3g} m, expected {lo:g} to "
                         f"{hi:g} m (is the mesh in metres?)")
    volume = abs(float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum()) / 6)
    box = float(np.prod(np.maximum(ext, 1e-300)))
    if not allow_shell and volume < 1e-4 * box:
        raise ValueError(f"{where}: encloses no volume ({volume:.3g} m^3 in a box of "
                         f"{box:.3g} m^3): a flat or open sheet, not a solid")
    return t

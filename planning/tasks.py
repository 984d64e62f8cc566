"""Tasks in wrench space (docs/design.md section 5).

A task is a set of unit basis directions ``t_i`` in wrench space, each with a positive
and a negative magnitude ``alpha_i+ >= 0 >= alpha_i-``. Planar wrenches are
``(fx, fy, mz)``; spatial ones ``(fx, fy, fz, tx, ty, tz)``.

Spec strings (case-insensitive):

- ``hypercube``: every axis with ``(1, -1)``;
- a signed axis, ``+mz`` or ``-fx``: that axis only, ``(1, 0)`` or ``(0, -1)``;
- a comma list of axes, ``fx,fy``: the hypercube on those axes only;
- a path to a JSON file::

      {"dimension": 3,
       "directions": [{"basis": [1, 0, 0], "alpha_plus": 0.2, "alpha_minus": -0.2}, ...],
       "name": "optional", "origin": [x, y]}

  Basis vectors are normalised; zero or non-finite ones are rejected, as are
  ``alpha_plus < 0``, ``alpha_minus > 0`` and a wrong dimension. ``origin`` (optional)
  is the task frame's origin for moments; the object centroid by default.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path

import numpy as np

from graspsense.modeling.base.files import read_json
from graspsense.modeling.base.tolerances import MIN_NORM, RANK_TOL

#: the largest task magnitude accepted (the planners' sums of squares stay far from
#: overflow)
MAX_MAGNITUDE = 1e6

__all__ = ["Task", "parse_task", "hypercube", "AXES_2D", "AXES_3D", "deemphasise",
           "trial_task", "GRAVITY"]

#: standard gravity (m/s^2), the trial's
GRAVITY = 9.81

AXES_2D = ("fx", "fy", "mz")
AXES_3D = ("fx", "fy", "fz", "tx", "ty", "tz")
_ALIASES_2D = {"tz": "mz", "m": "mz"}
_ALIASES_3D = {"mx": "tx", "my": "ty", "mz": "tz"}


@dataclass(frozen=True)
class Task:
    """A wrench-space task.

    Attributes
    ----------
    directions : ndarray, shape (N, D), float64
        Unit basis directions ``t_i`` (rows), D = 3 (planar) or 6.
    alpha_plus, alpha_minus : ndarray, shape (N,), float64
        Magnitudes, ``alpha_plus >= 0 >= alpha_minus``.
    name : str
    origin : ndarray, shape (2,) or (3,), or None
        Task-frame origin for moments; None means the object centroid.
    """

    directions: np.ndarray
    alpha_plus: np.ndarray
    alpha_minus: np.ndarray
    name: str = "task"
    origin: np.ndarray | None = None

    def __post_init__(self):
        d = np.asarray(self.directions, dtype=np.float64)
        ap = np.asarray(self.alpha_plus, dtype=np.float64).reshape(-1)
        am = np.asarray(self.alpha_minus, dtype=np.float64).reshape(-1)
        if d.ndim != 2 or d.shape[1] not in (3, 6) or d.shape[0] < 1:
            raise ValueError(f"task directions must have shape (N, 3) or (N, 6), got {d.shape}")
        if ap.shape != (d.shape[0],) or am.shape != (d.shape[0],):
            raise ValueError(
                f"expected {d.shape[0]} magnitudes per sign, got {ap.shape[0]} and {am.shape[0]}"
            )
        if not (np.all(np.isfinite(d)) and np.all(np.isfinite(ap)) and np.all(np.isfinite(am))):
            raise ValueError("task directions and magnitudes must be finite")
        norms = np.linalg.norm(d, axis=1)
        if np.any(norms < MIN_NORM):
            i = int(np.argmin(norms))
            raise ValueError(f"task direction {i} is a zero vector and cannot be normalised")
        if np.any(ap < 0):
            raise ValueError(f"alpha_plus must be >= 0, got {ap.min():g}")
        if np.any(am > 0):
            raise ValueError(f"alpha_minus must be <= 0, got {am.max():g}")
        if np.any(ap - am <= 0):
            i = int(np.argmin(ap - am))
            raise ValueError(f"direction {i} asks for nothing: alpha_plus must exceed "
                             f"alpha_minus, got {ap[i]:g} and {am[i]:g}")
        if max(np.max(ap), -np.min(am)) > MAX_MAGNITUDE:
            raise ValueError(f"task magnitudes must be at most {MAX_MAGNITUDE:g} (N, or N "
                             f"times the object's size for moments), got "
                             f"{max(np.max(ap), -np.min(am)):g}")
        object.__setattr__(self, "directions", d / norms[:, None])
        object.__setattr__(self, "alpha_plus", ap)
        object.__setattr__(self, "alpha_minus", am)
        if self.origin is not None:
            o = np.asarray(self.origin, dtype=np.float64).reshape(-1)
            if o.shape != (self.dim // 3 + 1,) or not np.all(np.isfinite(o)):
                raise ValueError(
                    f"task origin must be a finite point of {self.dim // 3 + 1} coordinates"
                )
            object.__setattr__(self, "origin", o)

    @property
    def dim(self) -> int:
        """Wrench-space dimension D (3 or 6)."""
        return self.directions.shape[1]

    @property
    def n(self) -> int:
        """Number of task directions N."""
        return self.directions.shape[0]

    @cached_property
    def basis(self) -> np.ndarray:
        """Orthonormal basis of the subspace the task spans, shape (r, D)."""
        u, s, vt = np.linalg.svd(self.directions, full_matrices=False)
        r = int(np.sum(s > RANK_TOL * s[0]))
        return vt[:r]

    @cached_property
    def projector(self) -> np.ndarray:
        """Orthogonal projector on the task subspace, shape (D, D)."""
        return self.basis.T @ self.basis

    @property
    def rank(self) -> int:
        """Dimension of the task subspace."""
        return self.basis.shape[0]

    def project(self, w: np.ndarray) -> np.ndarray:
        """Orthogonal projection of wrenches (..., D) on the task subspace (..., D)."""
        return w @ self.projector

    def to_dict(self) -> dict:
        out = {
            "name": self.name,
            "dimension": self.dim,
            "directions": [
                {"basis": t.tolist(), "alpha_plus": float(a), "alpha_minus": float(b)}
                for t, a, b in zip(self.directions, self.alpha_plus, self.alpha_minus,
                                   strict=True)
            ],
        }
        if self.origin is not None:
            out["origin"] = self.origin.tolist()
        return out


def _axes(dim: int):
    if dim == 3:
        return AXES_2D, _ALIASES_2D
    if dim == 6:
        return AXES_3D, _ALIASES_3D
    raise ValueError(f"wrench dimension must be 3 (planar) or 6, got {dim}")


def hypercube(dim: int = 3, axes=None, magnitude: float = 1.0) -> Task:
    """The hypercube task on ``axes`` (all by default): each axis with ``(m, -m)``."""
    names, _ = _axes(dim)
    idx = list(range(dim)) if axes is None else [names.index(a) for a in axes]
    d = np.eye(dim)[idx]
    k = len(idx)
    name = "hypercube" if axes is None else ",".join(names[i] for i in idx)
    return Task(d, np.full(k, magnitude), np.full(k, -magnitude), name=name)


def deemphasise(axis: str = "fx", weight: float = 0.2, dim: int = 3) -> Task:
    """The hypercube with one axis scaled down to ``(weight, -weight)``."""
    names, _ = _axes(dim)
    t = hypercube(dim)
    ap = t.alpha_plus.copy()
    am = t.alpha_minus.copy()
    i = names.index(axis)
    ap[i], am[i] = weight, -weight
    return Task(t.directions, ap, am, name=f"deemphasise-{axis}")


def trial_task(mass_kg: float, moment_scale_m: float, lever_m: float | None = None,
               gravity: float = GRAVITY) -> Task:
    """The wrenches the physics trial applies, as a 6-D task in the planner's units.

    The trial holds the object against its weight and pushes it by its weight along
    +-x, +-y and +-z; a disturbance of that force at the lever ``lever_m`` (the object's
    radius by default) is a moment of ``m g r`` about each axis. The planner divides
    moment channels by its moment scale ``rho`` (``moment_scale_m``), so the task is

    - forces: ``(m g, -m g)`` N on fx, fy, fz;
    - moments: ``(m g r / rho, -m g r / rho)`` on tx, ty, tz (N m over m: N).

    Parameters
    ----------
    mass_kg : float
        The object's mass (kg), > 0.
    moment_scale_m : float
        The planner's moment scale ``rho`` (m), > 0: the object's largest radius.
    lever_m : float or None
        The disturbance's lever ``r`` (m), >= 0; None: ``rho``.
    gravity : float
        Gravity's magnitude (m/s^2), > 0.

    Raises
    ------
    ValueError
        A mass, scale or gravity that is not a positive finite number, or a negative or
        non-finite lever.
    """
    for name, v in (("mass_kg", mass_kg), ("moment_scale_m", moment_scale_m),
                    ("gravity", gravity)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"trial_task: {name} must be a positive number, got {v}")
    lever = moment_scale_m if lever_m is None else lever_m
    if not (np.isfinite(lever) and lever >= 0):
        raise ValueError(f"trial_task: lever_m must be a number >= 0, got {lever_m}")
    weight = float(mass_kg) * float(gravity)
    mags = np.r_[np.full(3, weight), np.full(3, weight * lever / moment_scale_m)]
    keep = mags > 0  # no lever, no moment channels
    return Task(np.eye(6)[keep], mags[keep], -mags[keep], name="trial")


def _task_from_json(path: Path, dim: int) -> Task:
    data = read_json(path, "task")
    if not isinstance(data, dict) or not isinstance(data.get("directions"), list):
        raise ValueError(f'task file {path} must hold an object with a "directions" list')
    file_dim = data.get("dimension", dim)
    if isinstance(file_dim, bool) or file_dim != dim:
        raise ValueError(f"task file {path}: dimension {file_dim} does not match {dim}")
    from graspsense.modeling.base.checks import check_array, check_number
    from graspsense.modeling.base.limits import TASK_DIRECTIONS

    if len(data["directions"]) > TASK_DIRECTIONS:
        raise ValueError(f"task file {path}: {len(data['directions'])} directions, over the "
                         f"limit of {TASK_DIRECTIONS} (graspsense.modeling.base.limits)")
    dirs, ap, am = [], [], []
    for i, item in enumerate(data["directions"]):
        where = f"task file {path}: direction {i}"
        if not isinstance(item, dict) or "basis" not in item:
            raise ValueError(f"{where} needs a numeric 'basis'")
        basis = check_array(item["basis"], f"{where}: 'basis'", (dim,))
        a_p = check_number(item.get("alpha_plus", 1.0), f"{where}: 'alpha_plus'")
        a_m = check_number(item.get("alpha_minus", -1.0), f"{where}: 'alpha_minus'")
        dirs.append(basis)
        ap.append(a_p)
        am.append(a_m)
    if not dirs:
        raise ValueError(f"task file {path} has no directions")
    try:
        return Task(np.array(dirs), np.array(ap), np.array(am),
                    name=str(data.get("name", path.stem)), origin=data.get("origin"))
    except ValueError as exc:
        raise ValueError(f"task file {path}: {exc}") from exc


def parse_task(spec: str, dim: int = 3) -> Task:
    """Parse a task spec (see the module docstring).

    Raises
    ------
    ValueError
        Unknown axis, malformed spec, or an invalid JSON task; the message says which.
    """
    if isinstance(spec, Task):
        return spec
    names, aliases = _axes(dim)
    s = str(spec).strip()
    low = s.lower()
    if low == "hypercube":
        return hypercube(dim)
    if low.endswith(".json") or Path(s).is_file():
        return _task_from_json(Path(s), dim)
    if low and low[0] in "+-":
        axis = aliases.get(low[1:], low[1:])
        if axis not in names:
            raise ValueError(f"unknown task axis '{low[1:]}'; expected one of {', '.join(names)}")
        i = names.index(axis)
        ap, am = (1.0, 0.0) if low[0] == "+" else (0.0, -1.0)
        return Task(np.eye(dim)[[i]], [ap], [am], name=f"{low[0]}{axis}")
    parts = [p.strip() for p in low.split(",") if p.strip()]
    if not parts:
        raise ValueError("empty task spec")
    axes = []
    for p in parts:
        a = aliases.get(p, p)
        if a not in names:
            raise ValueError(
                f"unknown task '{spec}': expected hypercube, a signed axis such as +mz, "
                f"a comma list of {', '.join(names)}, or a JSON file"
            )
        if a in axes:
            raise ValueError(f"task axis '{a}' given twice")
        axes.append(a)
    return hypercube(dim, axes)

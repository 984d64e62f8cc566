"""Object sets beyond the catalogue: the meshes pybullet_data ships, and the fixed split
between the objects the project is developed on and the ones it is judged on.

pybullet_data holds 1,000 procedurally generated objects (``random_urdfs/NNN/NNN.urdf``,
from Google's grasping research: unions of a few primitive solids) and a handful of
modelled ones (a mug, a lego brick, a stone, a teddy, a jenga block, toys). Each is read
as its URDF places it: the first visual mesh, with the URDF's scale and ``rpy``
(the lego brick lies on its side in its file; the jenga block is a unit cube scaled to
15 x 5 x 3), then scaled uniformly so that its largest extent is the size asked for.

The split is fixed, and is how the project is judged:

- :data:`DEVELOPMENT`: ``random:100`` to ``random:999``; tune on these
  (:func:`development_sample` draws a fixed subset);
- :data:`HELD_OUT`: ``random:000`` to ``random:099`` and every named mesh of
  :data:`DATA_MESHES`; never tuned on, never looked at while choosing.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["DATA_MESHES", "RANDOM_COUNT", "DEVELOPMENT", "HELD_OUT", "DEFAULT_SIZE",
           "data_path", "random_path", "urdf_triangles", "development_sample", "is_held_out"]

#: Largest extent (m) an object of these sets is scaled to unless the spec says.
DEFAULT_SIZE = 0.08

#: How many procedurally generated objects pybullet_data ships (``000`` to ``999``).
RANDOM_COUNT = 1000

#: The named pybullet_data meshes an object spec can use (all held out).
DATA_MESHES = {
    "mug": "objects/mug.urdf",
    "lego": "lego/lego.urdf",
    "jenga": "jenga/jenga.urdf",
    "stone": "stone.obj",
    "teddy": "teddy_vhacd.urdf",
    "toys:concave_box": "toys/concave_box.urdf",
    "toys:cube": "toys/cube.obj",
    "toys:cylinder": "toys/cylinder.obj",
    "toys:prism": "toys/prism.obj",
    "toys:shape_sorter": "toys/shape_sorter.obj",
}

#: Tuned on: the object specs of random_urdfs 100-999.
DEVELOPMENT = tuple(f"random:{i:03d}" for i in range(100, RANDOM_COUNT))

#: Judged on, never tuned on: random_urdfs 000-099 and the named meshes.
HELD_OUT = tuple(f"random:{i:03d}" for i in range(100)) + tuple(DATA_MESHES)


def data_path() -> Path:
    """pybullet_data's folder."""
    import pybullet_data

    return Path(pybullet_data.getDataPath())


def random_path(index: int) -> Path:
    """The URDF of ``random_urdfs`` object ``index`` (0-999).

    Raises
    ------
    ValueError
        An index outside 0-999 (naming the range).
    """
    if not 0 <= index < RANDOM_COUNT:
        raise ValueError(f"random_urdfs has objects 000 to {RANDOM_COUNT - 1}, "
                         f"not {index}")
    return data_path() / "random_urdfs" / f"{index:03d}" / f"{index:03d}.urdf"


def _rpy_matrix(rpy) -> np.ndarray:
    """URDF's fixed-axis roll, pitch, yaw (rad) as a rotation (3, 3): Rz Ry Rx."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_euler("xyz", rpy).as_matrix()


def _numbers(text: str | None, n: int, default, where: str) -> np.ndarray:
    if text is None:
        return np.asarray(default, dtype=np.float64)
    try:
        vals = np.array([float(x) for x in text.split()], dtype=np.float64)
    except ValueError as exc:
        raise ValueError(f"{where}: '{text}' is not {n} numbers") from exc
    if vals.shape != (n,) or not np.all(np.isfinite(vals)):
        raise ValueError(f"{where}: expected {n} finite numbers, got '{text}'")
    return vals


def urdf_triangles(path) -> np.ndarray:
    """The triangles (n, 3, 3) float64 of a URDF's first visual mesh, in the link frame
    the URDF puts it in: the mesh's ``scale`` and its visual ``origin`` (``rpy`` and
    ``xyz``) applied, in the file's units (pybullet_data's are metres). A plain mesh
    file (not ``.urdf``) is read as it is.

    Raises
    ------
    ValueError
        The file is missing, is not a URDF with a visual mesh, or its mesh is unusable.
    """
    import xml.etree.ElementTree as ET

    from graspsense.modeling.base.files import read_mesh

    path = Path(path)
    if path.suffix.lower() != ".urdf":
        return read_mesh(path, metres=False)
    if not path.is_file():
        raise ValueError(f"URDF file {path} does not exist")
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as exc:
        raise ValueError(f"URDF file {path} is not XML: {exc}") from exc
    visual = root.find(".//visual")
    mesh = None if visual is None else visual.find("geometry/mesh")
    if mesh is None or not mesh.get("filename"):
        raise ValueError(f"URDF file {path} has no visual mesh")
    where = f"URDF file {path}"
    scale = _numbers(mesh.get("scale"), 3, (1.0, 1.0, 1.0), f"{where}: mesh scale")
    origin = visual.find("origin")
    rpy = _numbers(None if origin is None else origin.get("rpy"), 3, (0, 0, 0),
                   f"{where}: visual rpy")
    xyz = _numbers(None if origin is None else origin.get("xyz"), 3, (0, 0, 0),
                   f"{where}: visual xyz")
    t = read_mesh(path.parent / mesh.get("filename"), metres=False) * scale
    return t @ _rpy_matrix(rpy).T + xyz


def development_sample(n: int = 40, seed: int = 0) -> tuple:
    """``n`` development object specs drawn without replacement by ``seed``, in
    ascending order (the same for the same ``n`` and ``seed``)."""
    if not 1 <= n <= len(DEVELOPMENT):
        raise ValueError(f"a development sample has 1 to {len(DEVELOPMENT)} objects, "
                         f"not {n}")
    pick = np.random.default_rng(seed).choice(len(DEVELOPMENT), size=n, replace=False)
    return tuple(DEVELOPMENT[i] for i in np.sort(pick))


def is_held_out(spec: str) -> bool:
    """Whether an object spec names a held-out object (whatever its ``@SIZE``)."""
    name = spec.strip().lower().partition("@")[0]
    if name.startswith("random:"):
        try:
            return int(name[7:]) < 100
        except ValueError:
            return False
    return name in DATA_MESHES

"""The object catalogue: what the workcell can put on its table.

An object spec is a string:

========================  ===============================================================
spec                      object (metres; footprint centred, base at z = 0 of its frame)
========================  ===============================================================
``square`` ``lshape``     a prism extruded from that planar contour of modeling.planar.contours,
``triangle`` ``ngon:N``   ``@SIZE,HEIGHT`` optional: metres per contour unit (default
``polygon:FILE.json``     0.05) and height (default 0.06), e.g. ``lshape@0.04,0.05``
``cylinder[:R,H]``        radius R (0.04) and height H (0.08), 48 sides
``box:DX,DY,DZ``          an axis-aligned box
``cube[:S]``              a cube of side S (0.06)
``duck`` ``bunny``        models shipped in pybullet_data, scaled to about 10 cm
``random:N[@SIZE]``       pybullet_data's procedurally generated object N (0-999), as its
                          URDF places it, largest extent SIZE (default 0.08 m); turned
                          onto a face it rests on when it would not stand still as
                          placed (its centre of mass less than 1 mm inside its footprint)
``mug`` ``lego`` ...      pybullet_data's other meshes (:data:`sim.object_sets.DATA_MESHES`:
                          ``mug lego jenga stone teddy toys:NAME``), ``@SIZE`` and the
                          resting face as above
``PATH.obj|.stl``         any mesh file (trimesh), unscaled (metres) and unrotated: only
                          moved, so that its footprint is centred and its base at z = 0
========================  ===============================================================

Which of these objects the project is developed on and which it is judged on is fixed
in :mod:`sim.object_sets`.

Collision: a prism is split exactly into convex pieces (each triangle of its footprint's
ear-clipping triangulation, extruded), so the L-shape's notch is empty in physics too;
convex meshes collide as their hull; a data mesh made of closed convex shells (every
``random_urdfs`` object) collides as those shells, exactly, and its surface is the outer
surface of their union (the walls where shells touch or overlap, a sixth to a third of
the file's area, are inside the object: no one sees or touches them, so they are not
truth for a Chamfer distance); other meshes go through pybullet's V-HACD convex
decomposition, except held in place (``spawn(fixed=True)``, as for probing), where they
collide as their own triangles. Mass is density x volume (default 600 kg/m^3), inertia from the mesh
(trimesh), friction 0.8 lateral, 0.002 spinning, 0.0005 rolling.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np

from graspsense.modeling.base.limits import MESH_EXTENT_M
from graspsense.sim.object_sets import DATA_MESHES, DEFAULT_SIZE

__all__ = ["ObjectSpec", "make_object", "spawn", "spawn_table", "CATALOGUE", "catalogue",
           "COLLISION_MARGIN", "on_surface"]

#: pybullet pads convex shapes by a margin (1 mm here by default), which would put every
#: contact that far off the true surface; 0.1 mm keeps contacts stable and true.
COLLISION_MARGIN = 1e-4


def on_surface(point_W, normal_W) -> np.ndarray:
    """A contact point pybullet reports on an object, moved onto the object's surface.

    pybullet's contacts and ray hits lie on the collision shape padded by its margin, so
    they are ``COLLISION_MARGIN`` outside the surface (measured: 0.10 mm along the
    normal at 0.1 mm, 0.05 at 0.05); a touch sensor is calibrated for that.

    Parameters
    ----------
    point_W : array_like, shape (3,)
        The reported point (m, world).
    normal_W : array_like, shape (3,)
        The outward unit normal there.

    Returns
    -------
    ndarray, shape (3,), float64
    """
    return (np.asarray(point_W, dtype=np.float64).reshape(3)
            - COLLISION_MARGIN * np.asarray(normal_W, dtype=np.float64).reshape(3))


#: The most vertices pybullet takes for a visual mesh (2**17; more is a SystemError).
VISUAL_VERTICES = 2**17

CATALOGUE = {
    "square": "square prism, 10 cm side, 6 cm tall",
    "lshape": "L-shaped prism (concave), 10 cm outer sides, 5 cm arms, 6 cm tall",
    "triangle": "right isosceles triangular prism, 10 cm legs, 6 cm tall",
    "ngon:N": "regular N-gon prism, circumradius 5 cm, 6 cm tall",
    "polygon:FILE": "prism from a vertices JSON file, 5 cm per unit, 6 cm tall",
    "cylinder[:R,H]": "cylinder, radius 4 cm, height 8 cm by default",
    "box:DX,DY,DZ": "box of the given dimensions (m)",
    "cube[:S]": "cube, 6 cm side by default",
    "duck": "pybullet_data duck.obj, scaled to 10 cm (V-HACD collision)",
    "bunny": "pybullet_data bunny.obj, scaled to 10 cm (V-HACD collision)",
    "random:N[@SIZE]": "pybullet_data random_urdfs object N (0-999), largest extent "
                       "SIZE m (0.08)",
    "mug lego jenga stone teddy toys:NAME [@SIZE]": "pybullet_data meshes, largest extent "
                                                    "SIZE m (0.08)",
    "PATH.obj|PATH.stl": "a mesh file, metres, in its own frame but for the footprint "
                         "centred and the base at z = 0",
}


@dataclass
class ObjectSpec:
    """A catalogue object.

    Attributes
    ----------
    name : str
    triangles : ndarray, shape (n, 3, 3)
        Visual and ground-truth mesh in the object frame (m).
    pieces : list of ndarray (k_i, 3)
        Convex collision pieces (vertices); empty: decompose with V-HACD.
    density : float
        kg/m^3.
    color : tuple
        RGBA.
    param : str
        The surface coordinates a planner should use: ``prism`` for the catalogue's
        extrusions along z (prisms, cylinders, boxes), ``spherical`` for other meshes.
    """

    name: str
    triangles: np.ndarray
    pieces: list = field(default_factory=list)
    density: float = 600.0
    color: tuple = (0.8, 0.45, 0.25, 1.0)
    lateral_friction: float = 0.8
    spinning_friction: float = 0.002
    rolling_friction: float = 0.0005
    param: str = "spherical"

    @property
    def extent_m(self) -> np.ndarray:
        """The axis-aligned size (3,) of the mesh in the object frame (m)."""
        v = self.triangles.reshape(-1, 3)
        return v.max(0) - v.min(0)

    @property
    def mass(self) -> float:
        return self.density * self._trimesh().volume

    def _trimesh(self):
        return _as_trimesh(self.triangles)


def _floats(text: str, n: int, what: str) -> list[float]:
    try:
        vals = [float(x) for x in text.split(",")]
    except ValueError as exc:
        raise ValueError(f"object '{what}': '{text}' must be {n} "
                         f"number{'s' if n > 1 else ''}") from exc
    if len(vals) != n or not all(np.isfinite(vals)) or min(vals) <= 0:
        raise ValueError(f"object '{what}' needs {n} positive number(s), got '{text}'")
    return vals


def _prism_pieces(contour, size, height):
    from graspsense.modeling.base.geometry import triangulate_polygon

    v = (contour.vertices - contour.centroid) * size
    pieces = []
    for tri in triangulate_polygon(v):
        p = v[tri]
        pieces.append(np.r_[np.c_[p, np.zeros(3)], np.c_[p, np.full(3, height)]])
    return pieces


def _load_mesh_file(path: Path, metres: bool = True) -> np.ndarray:
    from graspsense.modeling.base.files import read_mesh

    return read_mesh(path, metres=metres)


def signed_volume(t: np.ndarray) -> float:
    """The volume (m^3) enclosed by triangles (n, 3, 3), positive when they are wound
    counterclockwise seen from outside (the divergence theorem: the sum of the
    tetrahedra from the origin)."""
    return float(np.einsum("ij,ij->i", t[:, 0], np.cross(t[:, 1], t[:, 2])).sum() / 6.0)


def _normalise(t: np.ndarray, target: float | None) -> np.ndarray:
    """Scale so the largest extent is ``target`` (if given), centre the footprint, base at
    0, and wind the triangles counterclockwise seen from outside (a file wound the other
    way has a negative volume, which pybullet takes for a negative, static mass)."""
    t = np.asarray(t, dtype=np.float64)
    if signed_volume(t) < 0:
        t = t[:, ::-1]
    v = t.reshape(-1, 3)
    lo, hi = v.min(0), v.max(0)
    s = 1.0 if target is None else target / float(np.max(hi - lo))
    c = np.array([(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, lo[2]])
    return (t - c) * s


def make_object(spec: str) -> ObjectSpec:
    """Build an object from a spec string (see the module table).

    Raises
    ------
    ValueError
        Unknown name, bad parameters, or an unreadable/broken mesh file.
    """
    from graspsense.modeling.meshes import box_mesh, prism_mesh
    from graspsense.modeling.planar.contours import make_contour

    s = spec.strip()
    low = s.lower()
    if low.endswith((".obj", ".stl")):
        t = _normalise(_load_mesh_file(Path(s)), None)
        return ObjectSpec(Path(s).name, t)
    if low in ("duck", "bunny"):
        import pybullet_data

        t = _load_mesh_file(Path(pybullet_data.getDataPath()) / f"{low}.obj", metres=False)
        if low == "duck":  # the duck's up axis is y (a proper rotation: no mirror)
            t = t[..., [0, 2, 1]] * np.array([1, -1, 1])
        return ObjectSpec(low, _normalise(t, 0.10), color=(0.9, 0.75, 0.2, 1.0))
    name, _, at = low.partition("@")
    if name.startswith("random:") or name in DATA_MESHES:
        return _data_object(s, name, at)
    size, height = (_floats(at, 2, s) if at else (0.05, 0.06))
    if name in ("square", "lshape", "triangle") or name.startswith(("ngon:", "polygon:",
                                                                  "randpoly:")):
        if name.startswith("polygon:"):
            contour = make_contour("polygon", s.partition(":")[2].partition("@")[0])
        else:
            contour = make_contour(name)
        return ObjectSpec(name, prism_mesh(contour, size, height),
                          _prism_pieces(contour, size, height), param="prism")
    if name.startswith("cylinder"):
        r, h = _floats(name.partition(":")[2], 2, s) if ":" in name else (0.04, 0.08)
        from graspsense.modeling.planar.contours import PolygonContour

        ang = 2 * np.pi * np.arange(48) / 48
        c = PolygonContour(np.c_[np.cos(ang), np.sin(ang)] * r)
        ring = c.vertices - c.centroid
        hull = np.r_[np.c_[ring, np.zeros(48)], np.c_[ring, np.full(48, h)]]  # convex
        return ObjectSpec("cylinder", prism_mesh(c, 1.0, h), [hull], param="prism")
    if name.startswith("box:"):
        dx, dy, dz = _floats(name[4:], 3, s)
        t = box_mesh((dx, dy, dz))
        return ObjectSpec("box", t, [t.reshape(-1, 3)], param="prism")
    if name.startswith("cube"):
        (a,) = _floats(name[5:], 1, s) if name.startswith("cube:") else (0.06,)
        t = box_mesh((a, a, a))
        return ObjectSpec("cube", t, [t.reshape(-1, 3)], param="prism")
    raise ValueError(f"unknown object '{spec}'; see 'graspsense objects' for the catalogue")


def _data_object(spec: str, name: str, at: str) -> ObjectSpec:
    """A pybullet_data object (``random:N`` or a :data:`DATA_MESHES` name) as its URDF
    places it, scaled so that its largest extent is ``@SIZE`` (default 8 cm), and turned
    onto a face it rests on when it would not stand still so (:func:`resting_margin`:
    25 of 40 development objects had their centre of mass outside, or within a
    millimetre of the edge of, the polygon they stood on, and tipped over on the table
    before the hand closed)."""
    from graspsense.sim.object_sets import data_path, random_path

    (size,) = _floats(at, 1, spec) if at else (DEFAULT_SIZE,)
    if not MESH_EXTENT_M[0] <= size <= MESH_EXTENT_M[1]:
        raise ValueError(f"object '{spec}': size {size:g} m is outside "
                         f"{MESH_EXTENT_M[0]:g}-{MESH_EXTENT_M[1]:g} m")
    if name.startswith("random:"):
        index = name[7:]
        if not index.isdigit():
            raise ValueError(f"object '{spec}': 'random:' needs an index 0-999, "
                             f"got '{index}'")
        path = random_path(int(index))
        label = f"random:{int(index):03d}"
    else:
        path, label = data_path() / DATA_MESHES[name], name
    tris, pieces = _data_surface(str(path), float(size))
    return ObjectSpec(label, tris.copy(), [p.copy() for p in pieces])


@lru_cache(maxsize=64)
def _data_surface(path: str, size: float) -> tuple:
    """A data mesh as :func:`_data_object` serves it, once per process: its triangles
    (n, 3, 3) and, when it is a union of closed convex shells (as every ``random_urdfs``
    object is), its outer surface (the walls where shells touch or overlap removed,
    :func:`modeling.union.union_surface`) with the shells' corners as exact collision
    pieces; otherwise the triangles as they are and no pieces (V-HACD decomposes it).
    When that does not stand still (:data:`REST_MARGIN_M`), the same turned by the first
    of :func:`rest_rotations` that does."""
    from graspsense.sim.object_sets import urdf_triangles

    raw = urdf_triangles(Path(path))
    tris, pieces = _surface_and_pieces(_normalise(raw, size))
    if resting_margin(tris) >= REST_MARGIN_M:
        return tris, pieces
    # tipped onto a face it would come to rest on: the least tilt that stands still
    for R in rest_rotations(tris)[:12]:
        turned = _surface_and_pieces(_normalise(raw @ R.T, size))
        if resting_margin(turned[0]) >= REST_MARGIN_M:
            return turned
    return tris, pieces


def _surface_and_pieces(tris: np.ndarray) -> tuple:
    from graspsense.modeling.union import convex_parts, union_surface

    parts, convex = convex_parts(tris)
    if not convex:
        return tris, ()
    pieces = tuple(np.unique(p.reshape(-1, 3), axis=0) for p in parts)
    return (union_surface(parts) if len(parts) > 1 else tris), pieces


#: an object whose centre of mass is less than this (m) inside the polygon it stands on
#: does not stay standing: a touch tips it
REST_MARGIN_M = 0.001


def _as_trimesh(tris: np.ndarray):
    """A trimesh of triangles (n, 3, 3), coincident vertices merged."""
    import trimesh

    t = np.asarray(tris, dtype=np.float64)
    return trimesh.Trimesh(t.reshape(-1, 3), np.arange(t.size // 3).reshape(-1, 3),
                           process=True)


def _centre_of_mass(tris: np.ndarray) -> np.ndarray:
    """The centre of mass (3,) of the solid the triangles bound (their vertices' mean
    when they bound none)."""
    tm = _as_trimesh(tris)
    return np.asarray(tm.center_mass if tm.is_volume else tm.vertices.mean(0))


def resting_margin(tris, tol: float = 5e-4) -> float:
    """How far (m) the centre of mass of the solid bounded by ``tris`` (n, 3, 3) lies inside
    the polygon it stands on (the convex hull of its points within ``tol`` of its lowest,
    seen from above); negative outside, ``-inf`` when it stands on an edge or a point. A
    solid stands still on a table when this is positive."""
    from scipy.spatial import ConvexHull, QhullError

    t = np.asarray(tris, dtype=np.float64)
    v = t.reshape(-1, 3)
    foot = np.unique(np.round(v[v[:, 2] <= v[:, 2].min() + tol, :2], 9), axis=0)
    if len(foot) < 3:
        return -np.inf
    try:
        hull = ConvexHull(foot)
    except QhullError:  # collinear: an edge
        return -np.inf
    com = _centre_of_mass(t)
    return float(-(hull.equations[:, :2] @ com[:2] + hull.equations[:, 2]).max())


def rest_rotations(tris) -> np.ndarray:
    """The rotations (k, 3, 3) that tip the solid bounded by ``tris`` (n, 3, 3) onto the
    faces of its convex hull it can rest on (trimesh's quasi-static stable poses), the
    least tilt first: each the smallest rotation that takes that face's outward normal
    to -z (no turn about the vertical), as the solid falls onto a face near the one it
    stood on, not onto its flattest."""
    from scipy.spatial.transform import Rotation
    from trimesh.poses import compute_stable_poses

    t = np.asarray(tris, dtype=np.float64)
    poses, _ = compute_stable_poses(_as_trimesh(t), center_mass=_centre_of_mass(t))
    down = np.array([0.0, 0.0, -1.0])
    normals = np.asarray(poses, dtype=np.float64)[:, :3, :3].transpose(0, 2, 1) @ down
    out = []
    for n in normals[np.argsort(-(normals @ down), kind="stable")]:
        axis = np.cross(n, down)
        s, c = np.linalg.norm(axis), float(n @ down)
        if s < 1e-12:
            out.append(np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0]))
        else:
            out.append(Rotation.from_rotvec(axis / s * np.arctan2(s, c)).as_matrix())
    return np.array(out)


def catalogue() -> dict:
    """Names and one-line descriptions."""
    return dict(CATALOGUE)


def _collision_shape(session, obj: ObjectSpec, tm, fixed: bool = False) -> int:
    """The collision shape of ``obj``, whose merged trimesh is ``tm``."""
    p = session.p
    if fixed and not obj.pieces:
        # Held in place (probing), a body may collide as its own triangles: V-HACD's
        # hulls lie millimetres off a curved surface (the duck's 2.7 mm at the median),
        # and a probe would report them. Bullet casts rays and sweeps contacts against a
        # triangle mesh without its margin, so the mesh is padded by it (each vertex out
        # along its normal) and reports as a convex shape does (on_surface).
        verts = np.asarray(tm.vertices) + COLLISION_MARGIN * np.asarray(tm.vertex_normals)
        return session.call("createCollisionShape", p.GEOM_MESH, vertices=verts.tolist(),
                            indices=np.asarray(tm.faces).reshape(-1).tolist(),
                            flags=p.GEOM_FORCE_CONCAVE_TRIMESH)
    if obj.pieces:
        # one OBJ object per convex piece: pybullet loads it as a compound of hulls
        from scipy.spatial import ConvexHull

        lines, base = [], 1
        for k, pc in enumerate(obj.pieces):
            hull = ConvexHull(pc)
            lines.append(f"o piece{k}")
            lines += [f"v {x:.9g} {y:.9g} {z:.9g}" for x, y, z in pc]
            lines += [f"f {a + base} {b + base} {c + base}" for a, b, c in hull.simplices]
            base += len(pc)
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "pieces.obj")
            Path(path).write_text("\n".join(lines) + "\n")
            return session.call("createCollisionShape", p.GEOM_MESH, fileName=path)
    with tempfile.TemporaryDirectory() as d:
        src, dst = os.path.join(d, "in.obj"), os.path.join(d, "out.obj")
        from graspsense.modeling.base.files import write_obj

        write_obj(src, obj.triangles)
        from graspsense.sim.engine import quiet_stdout

        with quiet_stdout():  # V-HACD reports its progress on stdout
            session.call("vhacd", src, dst, os.path.join(d, "log.txt"), resolution=50000)
        return session.call("createCollisionShape", p.GEOM_MESH, fileName=dst)


def spawn(session, obj: ObjectSpec, X_WO=None, fixed: bool = False, texture=None) -> int:
    """Create the object in a session; returns its body id.

    Parameters
    ----------
    X_WO : ndarray, shape (4, 4), optional
        Pose of the object frame in the world (default: identity).
    fixed : bool
        Mass zero (held in place), as for probing. A mesh without exact convex pieces
        then collides as its own triangles (a static concave mesh), not V-HACD's hulls.
    texture : int, optional
        A pybullet texture id for surface markings.
    """
    p = session.p
    X = np.eye(4) if X_WO is None else np.asarray(X_WO, dtype=np.float64)
    verts = _visual_triangles(obj.triangles).reshape(-1, 3)
    idx = np.arange(len(verts))
    if len(verts) > VISUAL_VERTICES:
        # each triangle with vertices of its own (flat shading) is too many for pybullet:
        # share them (a mesh this fine is a scan's, and smooth shading suits it)
        verts, idx = np.unique(verts, axis=0, return_inverse=True)
        idx = idx.reshape(-1)
    vis_kw = {"rgbaColor": list(obj.color)}
    if texture is not None:
        uv = np.c_[np.arctan2(verts[:, 1], verts[:, 0]) / (2 * np.pi) + 0.5,
                   verts[:, 2] / max(float(np.ptp(verts[:, 2])), 1e-9)]
        vis_kw = {"rgbaColor": [1, 1, 1, 1], "uvs": uv.tolist()}
    vis = session.call("createVisualShape", p.GEOM_MESH, vertices=verts.tolist(),
                       indices=idx.tolist(), **vis_kw)
    tm = obj._trimesh()
    col = _collision_shape(session, obj, tm, fixed)
    com = np.asarray(tm.center_mass) if tm.is_volume else verts.mean(0)
    mass = 0.0 if fixed else obj.mass
    quat = _quat_from_matrix(X[:3, :3])
    axes = np.eye(3)
    if tm.is_volume:  # the inertial frame on the principal axes of the mesh
        axes = np.array(tm.principal_inertia_vectors, dtype=np.float64).T.copy()
        if np.linalg.det(axes) < 0:
            axes[:, 2] *= -1
    body = session.call("createMultiBody", baseMass=mass, baseCollisionShapeIndex=col,
                        baseVisualShapeIndex=vis, basePosition=X[:3, 3].tolist(),
                        baseOrientation=quat, baseInertialFramePosition=com.tolist(),
                        baseInertialFrameOrientation=_quat_from_matrix(axes))
    dyn = {"lateralFriction": obj.lateral_friction, "spinningFriction": obj.spinning_friction,
           "rollingFriction": obj.rolling_friction, "collisionMargin": COLLISION_MARGIN}
    if not fixed and tm.is_volume:
        principal = obj.density * np.asarray(tm.principal_inertia_components)
        dyn["localInertiaDiagonal"] = np.maximum(principal, 1e-9).tolist()
    session.call("changeDynamics", body, -1, **dyn)
    if texture is not None:
        session.call("changeVisualShape", body, -1, textureUniqueId=texture)
    # Bullet keeps the body's broadphase box where its collision shape sat before the
    # inertial frame's offset was applied, until a collision pass: a ray cast before the
    # first step missed whatever lay outside that stale box (the upper half of an object
    # standing on z = 0), so a probe went through the object and reported free space
    session.call("performCollisionDetection")
    return body


def _visual_triangles(tris: np.ndarray, max_edge: float = 0.01) -> np.ndarray:
    """Split large triangles for the renderer: TinyRenderer interpolates depth affinely
    in screen space, which bends the depth of a large triangle by millimetres."""
    from graspsense.modeling.meshes import subdivide

    e = np.max(np.linalg.norm(tris - np.roll(tris, 1, axis=1), axis=2), axis=1)
    levels = np.clip(np.ceil(np.log2(np.maximum(e / max_edge, 1.0))), 0, 5).astype(int)
    parts = [subdivide(tris[levels == k], k) for k in np.unique(levels)]
    return np.concatenate(parts) if parts else tris


def spawn_table(session, half: float = 0.4) -> int:
    """The support: a static grey slab whose top face is the plane z = 0."""
    p = session.p
    ext = [half, half, 0.01]
    col = session.call("createCollisionShape", p.GEOM_BOX, halfExtents=ext)
    vis = session.call("createVisualShape", p.GEOM_BOX, halfExtents=ext,
                       rgbaColor=[0.55, 0.57, 0.6, 1])
    body = session.call("createMultiBody", baseMass=0, baseCollisionShapeIndex=col,
                        baseVisualShapeIndex=vis, basePosition=[0, 0, -0.01])
    session.call("changeDynamics", body, -1, lateralFriction=0.8)
    return body


def _quat_from_matrix(R: np.ndarray) -> list:
    from scipy.spatial.transform import Rotation

    return Rotation.from_matrix(R).as_quat().tolist()  # x, y, z, w as pybullet wants

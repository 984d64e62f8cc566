"""What a fingertip reports of its contact with the object (the grasp's own touch).

pybullet gives a fingertip's contact with the object as manifold points, possibly on
several faces (over an edge, in a crease), on the collision shape padded by its margin,
and, for a mesh without exact convex pieces, on V-HACD's hulls. A touch is one point on
the object's surface with its outward normal: :func:`strongest_region` picks the region
the fingertip presses hardest, :func:`onto_surface` takes a point on the hulls to the
object's own surface, and :func:`tip_contacts` reports every touching fingertip.
"""

from __future__ import annotations

import numpy as np

from graspsense.sim.objects import on_surface

__all__ = ["tip_contacts", "strongest_region", "onto_surface"]


def tip_contacts(session, h, body, X_WO_now, approximated=None) -> list:
    """The fingertips' contacts with the object at the end of the squeeze, one per
    touching finger: the point and outward normal of the region it presses hardest
    (:func:`strongest_region`) in the world (``point_W``, ``normal_W``) and in the
    object's frame at that moment (``point_O``, ``normal_O``: the squeeze may have
    shifted the object; the workcell knows its pose), its normal force (N). This is the
    grasp's own touch (opportunistic touch).

    Parameters
    ----------
    session : sim.engine.Session
    h : the loaded hand (``sim.hand.load_hand``): its body and fingertip links
    body : int
        The object.
    X_WO_now : ndarray, shape (4, 4)
        The object frame in the world at this moment.
    approximated : ObjectSpec, optional
        An object that collides as V-HACD's hulls (millimetres off a curved surface: the
        duck's fingertips touched them 1.8-2.8 mm from its surface): each point is taken
        to the nearest point of the object's own triangles and the normal to that face's
        (:func:`onto_surface`), as a fingertip on the real object would feel it.

    Returns
    -------
    list of dict
        Per touching finger: ``finger``, ``point_W``, ``normal_W``, ``point_O``,
        ``normal_O`` (m; unit normals, outward) and ``force_N``.
    """
    X_OW = np.linalg.inv(X_WO_now)
    surface = None if approximated is None else approximated.triangles
    out = []
    cps = [c for c in session.call("getContactPoints", h.body, body) if c[3] in h.tips]
    for f, link in enumerate(h.tips):
        mine = [c for c in cps if c[3] == link]
        if not mine:
            continue
        # contactNormalOnB points from the object (B) toward the fingertip (A): outward
        p, n, force = strongest_region(np.array([c[6] for c in mine], dtype=np.float64),
                                       np.array([c[7] for c in mine], dtype=np.float64),
                                       np.array([c[9] for c in mine], dtype=np.float64))
        p = on_surface(p, n)  # pybullet's contacts lie on the margin, outside the surface
        if surface is not None:
            p, n = onto_surface(surface, p, X_WO_now)
        out.append({"finger": f, "point_W": p.tolist(), "normal_W": n.tolist(),
                    "point_O": (X_OW[:3, :3] @ p + X_OW[:3, 3]).tolist(),
                    "normal_O": (X_OW[:3, :3] @ n).tolist(),
                    "force_N": force})
    return out


def onto_surface(tris_O, p_W, X_WO) -> tuple[np.ndarray, np.ndarray]:
    """The nearest point (3,) of the triangles ``tris_O`` (n, 3, 3) (object frame, wound
    outward) to ``p_W`` (3,), and that triangle's outward unit normal (3,), both in the
    world (m)."""
    from graspsense.modeling.base.geometry import closest_point_on_triangles, triangle_normals

    R, t = X_WO[:3, :3], X_WO[:3, 3]
    q, k = closest_point_on_triangles((p_W - t) @ R, tris_O)
    return R @ q + t, R @ triangle_normals(tris_O[k:k + 1])[0]


def strongest_region(points, normals, forces) -> tuple[np.ndarray, np.ndarray, float]:
    """One fingertip's contact with the object: the region that presses hardest.

    A fingertip over an edge or in a crease touches the object at places on different
    faces; their mean lies off the surface (on random:591 a fingertip touched 1 cm apart
    on two faces, and the mean was 4 mm from the truth). So the contact points whose
    normals lie within :data:`~graspsense.modeling.base.tolerances.CREASE_DEG` of the
    most loaded point's normal make the region (the manifold points of one face, or of
    faces meeting at less than a crease), and it is reported alone.

    Parameters
    ----------
    points : ndarray, shape (k, 3)
        Contact points on the object (m, world).
    normals : ndarray, shape (k, 3)
        Unit outward normals there (world).
    forces : ndarray, shape (k,)
        Normal forces (N), non-negative.

    Returns
    -------
    point : ndarray, shape (3,)
        The region's force-weighted mean point (m, world).
    normal : ndarray, shape (3,)
        Its force-weighted unit normal (world).
    force : float
        Its summed normal force (N).
    """
    from graspsense.modeling.base.checks import check_array
    from graspsense.modeling.base.tolerances import CREASE_DEG

    p = check_array(points, "points", (None, 3))
    n = check_array(normals, "normals", (len(p), 3))
    w = check_array(forces, "forces", (len(p),))
    if len(p) == 0:
        raise ValueError("a fingertip region needs at least one contact point, got none")
    if np.any(w < 0):
        raise ValueError("contact forces must be non-negative")
    same = n @ n[int(np.argmax(w))] >= np.cos(np.radians(CREASE_DEG))
    wt = np.maximum(w[same], 1e-9)
    normal = wt @ n[same]
    return (wt @ p[same] / wt.sum(), normal / max(float(np.linalg.norm(normal)), 1e-12),
            float(w[same].sum()))

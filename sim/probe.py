"""The tactile probe: touch an object along an approach ray.

Two modes:

``contact``
    a sphere of radius 3 mm on an arm is driven along the ray by a motor of bounded force
    (``force`` N) through the physics engine until it touches the (held) object; the
    engine's contact gives the point and the normal, and the normal force is the one that
    balances the arm's push there (:func:`_normal_force`), averaged over the last steps
    once the push has settled.
``ray``
    a ray cast: the first surface point along the ray and its normal, no force: fast.

Both report a miss as a miss (``hit = False``) when nothing lies within ``reach`` of the
origin. A noise model adds Gaussian position noise (``sigma_p``, m), a random tilt of the
normal (``sigma_n``, rad) and multiplicative force noise (``sigma_f``), from a seeded
generator. Points and normals are reported in the world frame; the normal points out of
the object, toward the probe.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from graspsense.modeling.base.geometry import tangent_basis
from graspsense.modeling.spatial.touch import PROBE_RADIUS
from graspsense.perception.dataset.touches import Touch
from graspsense.sim.engine import SETTINGS
from graspsense.sim.objects import on_surface

__all__ = ["ProbeNoise", "probe", "PROBE_RADIUS"]

#: the probe's sphere (kg) and its speed (m/s) until it touches: 0.5 mm a step at 480 Hz
PROBE_MASS = 0.01
APPROACH_SPEED = 0.24


@dataclass(frozen=True)
class ProbeNoise:
    """Noise model: position sigma (m), normal tilt sigma (rad), relative force sigma."""

    sigma_p: float = 0.0
    sigma_n: float = 0.0
    sigma_f: float = 0.0

    def __post_init__(self):
        if min(self.sigma_p, self.sigma_n, self.sigma_f) < 0:
            raise ValueError("noise standard deviations must be >= 0")


def _unit(v, what):
    v = np.asarray(v, dtype=np.float64).reshape(3)
    n = np.linalg.norm(v)
    if not np.isfinite(n) or n < 1e-12:
        raise ValueError(f"{what} must be a finite non-zero vector")
    return v / n


def _tilt(n, sigma, rng):
    if sigma == 0:
        return n
    t1, t2 = tangent_basis(n)
    dx, dy = rng.normal(0, sigma, 2)
    m = n + dx * t1 + dy * t2
    return m / np.linalg.norm(m)


def probe(session, body: int, origin, toward, mode: str = "contact", reach: float = 0.5,
          force: float = 2.0, noise: ProbeNoise | None = None, rng=None, t: float = 0.0,
          reason: str = "") -> Touch:
    """Probe ``body`` along the ray from ``origin`` toward the point ``toward``.

    Parameters
    ----------
    session : sim.engine.Session
    body : int
        The object (best spawned ``fixed`` so that the push does not move it).
    origin, toward : array_like, shape (3,)
        Ray start and a point it passes through (m, world).
    mode : {"contact", "ray"}
    reach : float
        Largest travel (m).
    force : float
        Push of the contact probe (N).

    Raises
    ------
    ValueError
        Unknown mode, non-finite input, or ``toward`` equal to ``origin``.
    """
    if mode not in ("contact", "ray"):
        raise ValueError(f"unknown probe mode '{mode}'; expected contact or ray")
    o = np.asarray(origin, dtype=np.float64).reshape(3)
    if not np.all(np.isfinite(o)):
        raise ValueError("probe origin must be finite")
    d = _unit(np.asarray(toward, dtype=np.float64).reshape(3) - o, "probe direction")
    noise = noise or ProbeNoise()
    rng = np.random.default_rng(0) if rng is None else rng
    if mode == "ray":
        hit = session.call("rayTest", o.tolist(), (o + reach * d).tolist())[0]
        if hit[0] != body:
            # free space up to whatever else the ray met (the table), or its whole reach
            free = reach * float(hit[2]) if hit[0] >= 0 else reach
            return Touch(t, o, d, False, None, None, 0.0, reason, free)
        point, normal, fn = np.asarray(hit[3]), np.asarray(hit[4]), 0.0
    else:
        res = _contact_probe(session, body, o, d, reach, force)
        if not isinstance(res, tuple):
            return Touch(t, o, d, False, None, None, 0.0, reason, float(res))
        point, normal, fn = res
    normal = _unit(normal, "contact normal")
    point = on_surface(point, normal)  # off pybullet's margin
    point = point + rng.normal(0, noise.sigma_p, 3) if noise.sigma_p else point
    normal = _tilt(normal, noise.sigma_n, rng)
    fn = fn * (1 + rng.normal(0, noise.sigma_f)) if noise.sigma_f else fn
    return Touch(t, o, d, True, point, normal, float(fn), reason)


def _frame_x_to(d: np.ndarray) -> tuple[np.ndarray, list]:
    """A right-handed frame whose x axis is the unit vector ``d`` (3,): its rotation
    matrix (3, 3), columns ``d, t1, t2`` (:func:`tangent_basis`), and the same as a
    quaternion (x, y, z, w) for pybullet."""
    from scipy.spatial.transform import Rotation

    x = np.asarray(d, dtype=np.float64)
    R = np.c_[x, *tangent_basis(x)]
    return R, Rotation.from_matrix(R).as_quat().tolist()


#: The flattest a contact may meet the approach and still have its normal force read off
#: the arm's push (degrees between the surface and the approach line): at most
#: ``push / sin(WEDGE_DEG)``, 57 times the push.
WEDGE_DEG = 1.0


def _normal_force(push: float, normal, d: np.ndarray) -> float:
    """The normal force (N) at a contact of outward ``normal`` (3,) that balances the
    arm's ``push`` (N, the motor's force along its axis) on the approach ``d`` (3,):
    ``push / cos(angle between normal and -d)``, the cosine floored at ``sin(WEDGE_DEG)``.

    The arm holds the sphere rigidly across its line, so a surface the approach meets at
    a small angle wedges it, and the normal force that balances the push grows as
    ``1 / sin``: 57 N for 2 N at 2 degrees, as the engine has it. Flatter than a degree
    the engine's own figure is its solver's (5e9 N on one development object, a ledge
    the line ran along 3 mm above), which no arm would bear."""
    facing = max(-float(np.dot(normal, d)), np.sin(np.radians(WEDGE_DEG)))
    return push / facing


def _contact_probe(session, body, o, d, reach, force):
    p = session.p
    # the ray cast tells where contact will happen; start the sphere 1 cm before that
    first = session.call("rayTest", o.tolist(), (o + reach * d).tolist())[0]
    if first[0] != body:  # a miss: the free travel (up to the table, or the whole reach)
        return reach * float(first[2]) if first[0] >= 0 else reach
    dist = float(np.linalg.norm(np.asarray(first[3]) - o))
    start = o + max(0.0, dist - 0.01 - PROBE_RADIUS) * d
    col = session.call("createCollisionShape", p.GEOM_SPHERE, radius=PROBE_RADIUS)
    # the arm: a fixed base on the approach line and the sphere on a prismatic joint
    # along it, driven at a set speed by a motor whose force is capped at the push. The
    # joint holds the sphere on the line (an arm is stiff across its approach); a
    # constraint capped at the push instead caps each of its world axes, so on an object
    # turned about z its push leaned off the line and the sphere slid along the surface
    # (2 mm at the median of the development objects' touches) and pushed harder than set
    R_WL, q_WL = _frame_x_to(d)
    sphere = session.call(
        "createMultiBody", baseMass=0.0, baseCollisionShapeIndex=-1,
        basePosition=start.tolist(), baseOrientation=q_WL,
        linkMasses=[PROBE_MASS], linkCollisionShapeIndices=[col], linkVisualShapeIndices=[-1],
        linkPositions=[[0.0, 0.0, 0.0]], linkOrientations=[[0.0, 0.0, 0.0, 1.0]],
        linkInertialFramePositions=[[0.0, 0.0, 0.0]],
        linkInertialFrameOrientations=[[0.0, 0.0, 0.0, 1.0]], linkParentIndices=[0],
        linkJointTypes=[p.JOINT_PRISMATIC], linkJointAxis=[[1.0, 0.0, 0.0]])
    try:
        session.call("changeDynamics", sphere, 0, lateralFriction=0.0, linearDamping=0.9,
                     jointDamping=0.0)
        session.call("setJointMotorControl2", sphere, 0, p.VELOCITY_CONTROL,
                     targetVelocity=APPROACH_SPEED, force=force)
        # the arm carries the sphere's weight (a force in the link's frame, which is the
        # base's: x along the approach)
        lift = (R_WL.T @ [0.0, 0.0, -PROBE_MASS * SETTINGS["gravity"]]).tolist()
        samples = []
        for _ in range(2000):
            session.call("applyExternalForce", sphere, 0, lift, [0.0, 0.0, 0.0],
                         p.LINK_FRAME)
            session.step()
            cps = session.call("getContactPoints", sphere, body, 0)
            if cps:
                c = max(cps, key=lambda c: c[9])
                push = abs(float(session.call("getJointState", sphere, 0)[3]))
                samples.append((np.asarray(c[6]), np.asarray(c[7]), _normal_force(push, c[7], d)))
                if len(samples) >= 60:
                    break
            elif session.call("getJointState", sphere, 0)[0] + float((start - o) @ d) > reach:
                return 0.0  # the ray met the object but the sphere did not: travel unknown
        if not samples:
            return 0.0
        last = samples[-20:]
        point = np.mean([s[0] for s in last], axis=0)
        # contactNormalOnB points from the object (B) toward the probe (A): outward
        normal = np.mean([s[1] for s in last], axis=0)
        fn = float(np.mean([s[2] for s in last]))
        return point, normal, fn
    finally:
        session.call("removeBody", sphere)

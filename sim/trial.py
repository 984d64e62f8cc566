"""Grasp execution and the physics trial (docs/design.md section 9).

A grasp is a list of fingertip contacts in the object frame: points ``p_O`` (m) and the
inward surface normals ``n_O`` there. The trial:

1. *place*: the object stands on the table at ``X_WO``; the palm is put above the contacts
   (:func:`sim.hand.palm_pose_for`) and every finger's IK solved; a finger that cannot
   reach its contact is an error naming it (the plan must be re-planned, not sent);
2. *approach*: the fingers are set back from their contacts along the normals, each by
   the largest standoff of ``modeling.hand.APPROACH_STANDOFFS`` (2 cm down to 3 mm) it
   reaches (:func:`modeling.hand.approach_hand`); only
   the fingertips collide with the object (a fingertip grasp: the links and the palm do
   not, so nothing but the planned contacts can hold it);
3. *close and squeeze*: position control drives each tip, along a straight line in joint
   space, to its contact; once every fingertip touches (or after a timeout) on to a
   target ``squeeze`` metres inside the surface, scaled per finger by the
   grasp's internal-force null space (the weights ``lambda >= 1`` with
   ``sum lambda_j n_j = 0``, uniform where there are none), with bounded joint torques:
   the fingers press with bounded force;
4. *release*: the table is removed and the object held against gravity for ``hold`` s;
   The fingertips' contacts at the end of the squeeze are reported (``contacts``: point,
   outward normal, force per finger, world frame) for the model to integrate;
5. *perturb*: a force of the object's weight (default) pushes along +x, -x, +y, -y, +z, -z
   in turn, ``push`` s each.

The grasp *holds* when the object stays within 2 cm and 15 degrees of its pose in the
hand frame at the end of the squeeze, throughout 4 and 5. Per phase the trial records
fingertip contact counts, mean normal force, and the displacement and rotation at its end
(``displacement_m``, ``rotation_deg``) and the worst within it (``max_displacement_m``,
``max_rotation_deg``; 0 while closing, before the pose in the hand is taken).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.base.reprs import short_repr
from graspsense.modeling.hand import approach_hand
from graspsense.sim.engine import SETTINGS, Session
from graspsense.sim.fingertips import tip_contacts
from graspsense.sim.hand import HandSpec, load_hand, palm_pose_for, solve_hand
from graspsense.sim.objects import make_object, spawn, spawn_table

__all__ = ["TrialConfig", "TrialResult", "run_trial", "UnreachableGrasp", "read_grasp",
           "trial_figure", "grip_torque"]


class UnreachableGrasp(ValueError):
    """A finger cannot reach its contact: re-plan, do not send."""


@dataclass(frozen=True)
class TrialConfig:
    """The trial's settings.

    Attributes
    ----------
    squeeze : float
        How far (m) past each contact the fingertips are driven, scaled by the contact's
        weight in the grasp's null space. 2 mm (it was 8): driven that far past, every
        finger presses at its torque limit whatever its weight, and the planned grasps
        of 40 development objects (two seeds each) held 53 times in 80 at 8 mm against
        67 at 2 mm, the catalogue's 53 of 60 at 2 mm (measured while the fingertips'
        friction was 0.4, before ``sim.hand.load_hand`` mended it). One hand-made grasp
        holds only at 8 mm: a lone finger against two close together on the cube's
        opposite face (the tests keep it as a known failure).
    grip_torque : float or None
        The joints' torque limit (N m) while they close and hold; None: the object's
        weight at ``grip_lever_m``, at least ``grip_torque_min``, at most the hand's own
        (``HandSpec.max_torque``, 1 N m). The squeeze drives every finger to this limit,
        so it sets the grip, about the torque over a link's length (10 cm) per finger: a
        light object gets 0.3 N m (the 40 development objects, 4-70 g), the catalogue's
        130-270 g objects 0.5-1 N m. At 1 N m the fingers pressed 30-110 N on the light
        objects, an unbalanced squeeze under which they crept round in the hand under the
        pushes (on 12 runs of development objects 7 held at 1 N m, 11 at 0.5, all 12 at
        0.3 N m, which presses 8-28 N on them); at 0.3 N m the catalogue's 270 g L-prism
        slipped in all 10 runs of ``bench grasp``, which hold at 1 N m.
    grip_lever_m, grip_torque_min : float
        See ``grip_torque``.
    close_ramp_s : float
        The fingers' joint targets move from the approach posture to the squeeze along a
        straight line in joint space over this long (s), the path the planner checks
        clear of the table and the object (``planning.spatial.reach.closing_clearance``);
        given at once, the joints' own paths had dipped fingertips onto the table. Short:
        some objects do not stand still on the table by themselves (their file's pose is
        not a resting one), and fingers that arrive slowly find them fallen (on 16 runs
        of development objects that had failed: 10 held at 0 s, 14 at 0.05 s, 8 at
        0.1 s).
    guarded : bool
        Close in two legs: to the contact postures (not past them), then, once every
        fingertip touches (or ``guard_timeout_s`` after the first leg ends), on to the
        squeeze; else straight to the squeeze. Driven straight past its contact, the first
        fingertip to arrive presses before the others touch: a 5 g development object
        turned 24 degrees (it holds now; 73 of 80 development runs held, 72 before).
    guard_timeout_s : float
        See ``guarded``.
    close_s, hold_s, push_s : float
        Durations (s): closing on the support, holding once the support is gone, and each
        of the six pushes.
    push_force : float or None
        The push (N); None: the object's weight.
    max_displacement, max_rotation_deg : float
        The grasp holds while the object stays within this distance (m) and angle (deg)
        of its pose in the closed hand.
    """

    squeeze: float = 0.002
    grip_torque: float | None = None
    grip_lever_m: float = 0.4
    grip_torque_min: float = 0.3
    close_ramp_s: float = 0.05
    guarded: bool = True
    guard_timeout_s: float = 0.2
    close_s: float = 0.6
    hold_s: float = 1.0
    push_s: float = 1.0
    push_force: float | None = None  # N; default: the object's weight
    max_displacement: float = 0.02
    max_rotation_deg: float = 15.0


@dataclass
class TrialResult:
    """A trial's outcome: whether it held, the worst displacement (m) and rotation (deg),
    per phase its contacts and forces, the palm pose ``X_WH`` and finger assignment, the
    IK residual (m), simulated and wall time (s), the motion trace, and the fingertips'
    contacts at the end of the closing (:func:`_tip_contacts`)."""

    __repr__ = short_repr

    held: bool
    max_displacement_m: float
    max_rotation_deg: float
    phases: list = field(default_factory=list)
    X_WH: list | None = None
    assignment: list | None = None
    ik_residual_m: float = 0.0
    sim_time_s: float = 0.0
    wall_time_s: float = 0.0
    trace: dict = field(default_factory=dict)
    contacts: list = field(default_factory=list)

    def to_json(self) -> dict:
        return {"held": self.held, "contacts": self.contacts,
                "max_displacement_m": self.max_displacement_m,
                "max_rotation_deg": self.max_rotation_deg, "phases": self.phases,
                "X_WH": self.X_WH, "assignment": self.assignment,
                "ik_residual_m": self.ik_residual_m, "sim_time_s": self.sim_time_s,
                "wall_time_s": self.wall_time_s, "trace": self.trace}


def read_grasp(path) -> tuple[np.ndarray, np.ndarray]:
    """Read ``{"contacts": [{"p_O": [..], "n_O": [..]}, ...]}``; returns points, normals."""
    from pathlib import Path

    from graspsense.modeling.base.files import read_json

    path = Path(path)
    d = read_json(path, "grasp")
    if not isinstance(d, dict) or not isinstance(d.get("contacts"), list) or not d["contacts"]:
        raise ValueError(f'grasp file {path} needs a non-empty "contacts" list')
    from graspsense.modeling.base.checks import check_array
    from graspsense.modeling.base.limits import OPTIONS

    if len(d["contacts"]) > OPTIONS["fingers"][1]:
        raise ValueError(f"grasp file {path}: {len(d['contacts'])} contacts, more than the "
                         f"hand's {OPTIONS['fingers'][1]} fingers")
    pts, nrm = [], []
    for k, c in enumerate(d["contacts"]):
        where = f"grasp file {path}: contacts[{k}]"
        if not isinstance(c, dict) or "p_O" not in c or "n_O" not in c:
            raise ValueError(f"{where} needs numeric 'p_O' and 'n_O'")
        p = check_array(c["p_O"], f"{where}.p_O (3 finite numbers, m)", (3,))
        n = check_array(c["n_O"], f"{where}.n_O (3 finite numbers)", (3,))
        if np.abs(p).max() > 10 or np.abs(n).max() > 1e6:
            raise ValueError(f"{where}: p_O must lie within 10 m and n_O be at most 1e6 long")
        if np.linalg.norm(n) < 1e-9:
            raise ValueError(f"grasp file {path}: contacts[{k}] 'n_O' is a zero vector")
        pts.append(p)
        nrm.append(n / np.linalg.norm(n))
    return np.array(pts), np.array(nrm)


def check_grasp(spec, points_O, normals_in_O, where: str = "grasp",
                max_off: float = 0.02) -> None:
    """Refuse a grasp whose contacts are not on ``spec``'s surface or whose normals do not
    point into the object (the convention of :func:`read_grasp`'s files).

    Parameters
    ----------
    points_O, normals_in_O : ndarray, shape (k, 3)
        Contact points (m) and inward unit normals, object frame.
    max_off : float
        How far (m) a contact may lie from the surface.

    Raises
    ------
    ValueError
        ``{where}: contact k lies X mm from the object's surface`` or ``... its normal
        points out of the object (n_O must point inward)``.
    """
    from graspsense.modeling.base.geometry import point_triangle_distance, triangle_normals

    tris = spec.triangles
    out = triangle_normals(tris)
    for k, (p, n) in enumerate(zip(points_O, normals_in_O, strict=True)):
        d = point_triangle_distance(p, tris)
        if d.min() > max_off:
            raise ValueError(f"{where}: contact {k} lies {d.min() * 1e3:.1f} mm from the "
                             f"object's surface (at most {max_off * 1e3:.0f} mm)")
        near = d <= d.min() + 1e-6
        if np.max(-(out[near] @ n)) <= 0:
            raise ValueError(f"{where}: contact {k}'s normal points out of the object "
                             "(n_O must point inward, into the object)")


def _squeeze_weights(n_in: np.ndarray) -> np.ndarray:
    from scipy.optimize import nnls

    d, res = nnls(n_in.T, -n_in.T @ np.ones(len(n_in)))
    if res > 1e-6 * len(n_in):
        return np.ones(len(n_in))
    w = 1.0 + d
    return w / w.max()


def _rotation_deg(R: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip((np.trace(R) - 1) / 2, -1, 1))))


def _palm(hand: HandSpec, palm, X_WO, p_W, out_W):
    """The palm pose (world), the contact per finger and the fingers' IK solutions: the
    planner's palm when given (``(X_OH, assignment)``, or ``(X_OH, assignment, joints)``
    with the planner's posture per finger, None where it has none, to start the IK
    from), else placed here.

    Raises
    ------
    UnreachableGrasp, ValueError
    """
    if palm is None:
        X_WH, assign, sols = palm_pose_for(hand, p_W, out_W)
    else:
        X_WH = X_WO @ np.asarray(palm[0], dtype=np.float64)
        assign = np.asarray(palm[1], dtype=int)
        if assign.shape != (hand.fingers,):
            raise ValueError(f"palm assignment needs one entry per finger ({hand.fingers}), "
                             f"got {assign.shape}")
        joints = palm[2] if len(palm) > 2 else None
        if joints is not None and len(joints) != hand.fingers:
            raise ValueError(f"palm joints need one entry per finger ({hand.fingers}), "
                             f"got {len(joints)}")
        sols = solve_hand(hand, X_WH, p_W, out_W, assign, q0=joints)
    for f, sol in enumerate(sols):
        if sol is not None and not sol.reachable:
            raise UnreachableGrasp(f"finger {f} cannot reach contact {assign[f]} "
                                   f"(IK residual {sol.residual * 1e3:.1f} mm)")
    return X_WH, assign, sols


def grip_torque(cfg: TrialConfig, hand: HandSpec, weight_N: float) -> float:
    """The joints' torque limit (N m) while they grasp an object of ``weight_N``
    (:class:`TrialConfig`'s ``grip_torque``)."""
    if cfg.grip_torque is not None:
        return float(cfg.grip_torque)
    return float(min(hand.max_torque, max(cfg.grip_torque_min, cfg.grip_lever_m * weight_N)))


def _close_fingers(s, h, body, hand, X_WH, p_W, out_W, assign, sols, cfg: TrialConfig,
                   torque: float):
    """Fingers at their approach standoffs (:func:`modeling.hand.approach_hand`, 2 cm where
    they reach it), then position control toward the contacts pushed
    ``cfg.squeeze`` (scaled by each contact's null-space weight) into the object, along
    a straight line in joint space (the returned :class:`_JointRamp`), each joint within
    ``torque`` (N m); idle fingers open.
    The standoff and squeeze postures start from each finger's contact posture ``sols``
    (one IK branch along the closing). Only the fingertips collide with the object (a
    fingertip grasp: the trial judges the planned contact set and nothing else)."""
    for link in range(-1, s.call("getNumJoints", h.body)):
        if link not in h.tips:
            s.call("setCollisionFilterPair", h.body, body, link, -1, 0)
    w = _squeeze_weights(-out_W)
    q0 = [None if x is None else x.q for x in sols]
    pre, _ = approach_hand(hand, X_WH, p_W, out_W, assign, q0=q0)
    press = solve_hand(hand, X_WH, p_W, out_W, assign, standoff=-cfg.squeeze * w, q0=q0)
    starts, mids, targets = [], [], []
    for f in range(hand.fingers):
        if assign[f] < 0:
            target = np.r_[0.0, hand.flexion_limits[0], np.zeros(hand.joints_per_finger - 2)]
            start = mid = target
        else:
            start, mid, target = pre[f].q, sols[f].q, press[f].q
        for j, qj in zip(h.joints[f], start, strict=True):
            s.call("resetJointState", h.body, j, float(qj))
        starts.append(np.asarray(start, dtype=np.float64))
        mids.append(np.asarray(mid, dtype=np.float64))
        targets.append(np.asarray(target, dtype=np.float64))
    tips = {h.tips[f] for f in range(hand.fingers) if assign[f] >= 0}

    def touching() -> bool:
        return tips <= {c[3] for c in s.call("getContactPoints", h.body, body)}

    guard = (mids, touching, cfg.guard_timeout_s) if cfg.guarded else None
    ramp = _JointRamp(s, h, starts, targets, cfg.close_ramp_s, torque, guard=guard)
    ramp.apply(0.0)
    return ramp


class _JointRamp:
    """Position control of every finger toward a target that moves from ``starts`` to
    ``targets`` (per finger, (J,) each) along a straight line in joint space over
    ``ramp_s`` seconds, then stays; each joint's torque within ``torque`` (N m).

    With ``guard = (mids, touching, timeout_s)`` the line has two legs: to ``mids`` over
    ``ramp_s``; there the targets wait until ``touching()`` is true or ``timeout_s`` has
    passed; then on to ``targets`` over ``ramp_s``."""

    def __init__(self, s, h, starts, targets, ramp_s: float, torque: float, guard=None):
        self.s, self.h = s, h
        self.ramp, self.torque, self.done = float(ramp_s), float(torque), False
        if guard is None:
            self.legs = [(starts, targets)]
            self.touching, self.timeout = None, 0.0
        else:
            mids, self.touching, self.timeout = guard
            self.legs = [(starts, mids), (mids, targets)]
        self.leg, self.t, self.waited = 0, 0.0, None

    def apply(self, dt: float) -> None:
        """Set the joints' targets for the next step (after the last leg, once)."""
        if self.done:
            return
        self.t += dt
        if self.waited is not None:  # at the guard: wait for every fingertip, or time out
            self.waited += dt
            if not (self.touching() or self.waited >= self.timeout):
                return
            self.leg, self.t, self.waited = 1, 0.0, None
        a = 1.0 if self.ramp <= 0 else min(self.t / self.ramp, 1.0)
        q0s, q1s = self.legs[self.leg]
        s, h = self.s, self.h
        J = h.spec.joints_per_finger
        for f, (q0, q1) in enumerate(zip(q0s, q1s, strict=True)):
            s.call("setJointMotorControlArray", h.body, h.joints[f], s.p.POSITION_CONTROL,
                   targetPositions=(q0 + a * (q1 - q0)).tolist(),
                   forces=[self.torque] * J, positionGains=[0.3] * J)
        if a >= 1.0:
            if self.leg + 1 < len(self.legs):
                self.waited = 0.0
            else:
                self.done = True


def _phases(cfg: TrialConfig) -> list:
    """``(name, duration_s, push direction or None)``: close, hold (the support goes), and
    a push along +-x, +-y, +-z."""
    plan = [("close", cfg.close_s, None), ("hold", cfg.hold_s, None)]
    for axis, name in ((0, "x"), (1, "y"), (2, "z")):
        for sign in (1.0, -1.0):
            e = np.zeros(3)
            e[axis] = sign
            plan.append((f"push {'+' if sign > 0 else '-'}{name}", cfg.push_s, e))
    return plan


class _Watch:
    """The object's motion against its pose in the closed hand: the worst displacement
    and rotation over the trial and within the current phase (``phase_d``, ``phase_r``,
    from :meth:`start_phase`), and a trace sampled at 48 Hz."""

    def __init__(self):
        self.X_ref = None
        self.worst_d = self.worst_r = 0.0
        self.phase_d = self.phase_r = 0.0
        self.trace = {"t": [], "displacement_m": [], "rotation_deg": [], "phase": []}

    def start_phase(self) -> None:
        self.phase_d = self.phase_r = 0.0

    def see(self, X, t_sim: float, phase: str) -> None:
        dpos = float(np.linalg.norm(X[:3, 3] - self.X_ref[:3, 3]))
        drot = _rotation_deg(self.X_ref[:3, :3].T @ X[:3, :3])
        self.worst_d, self.worst_r = max(self.worst_d, dpos), max(self.worst_r, drot)
        self.phase_d, self.phase_r = max(self.phase_d, dpos), max(self.phase_r, drot)
        tr = self.trace
        if len(tr["t"]) == 0 or t_sim - tr["t"][-1] >= 1 / 48 - 1e-9:
            tr["t"].append(t_sim)
            tr["displacement_m"].append(dpos)
            tr["rotation_deg"].append(drot)
            tr["phase"].append(phase)


def _run_phase(s, h, body, name, dur, direction, push, watch: _Watch, t_sim: float,
               control=None):
    """Step one phase (``control``, when given, sets the fingers' targets before each
    step); returns the phase's record inputs ``(counts, forces)`` and the simulated time
    at its end."""
    steps = int(round(dur / SETTINGS["time_step"]))
    counts, forces = [], []
    for _ in range(steps):
        if control is not None:
            control.apply(SETTINGS["time_step"])
        if direction is not None:
            com = s.call("getBasePositionAndOrientation", body)[0]
            s.call("applyExternalForce", body, -1, (push * direction).tolist(), com,
                   s.p.WORLD_FRAME)
        s.step()
        t_sim += SETTINGS["time_step"]
        if name != "close":
            watch.see(s.pose(body), t_sim, name)
        cps = [c for c in s.call("getContactPoints", h.body, body) if c[3] in h.tips]
        counts.append(len({c[3] for c in cps}))
        forces.append(sum(c[9] for c in cps))
    return counts, forces, t_sim


def run_trial(obj, points_O, normals_in_O, X_WO=None, hand: HandSpec | None = None,
              config: TrialConfig | None = None, palm=None) -> TrialResult:
    """Execute a grasp on ``obj`` (spec string or ObjectSpec) and run the physics trial.

    ``palm``, optional, is ``(X_OH, assignment)`` or ``(X_OH, assignment, joints)``: the
    palm pose in the object frame, the contact index per finger (-1 idle) the planner
    kept the contacts reachable from, and its posture per finger (the IK starts there);
    otherwise the palm is placed by :func:`sim.hand.palm_pose_for`.

    Raises
    ------
    UnreachableGrasp
        When a finger cannot reach its contact.
    ValueError
        More contacts than fingers, or bad input.
    """
    t_wall = time.perf_counter()
    spec = make_object(obj) if isinstance(obj, str) else obj
    hand = hand or HandSpec()
    cfg = config or TrialConfig()
    p_O = np.asarray(points_O, dtype=np.float64).reshape(-1, 3)
    n_in_O = np.asarray(normals_in_O, dtype=np.float64).reshape(-1, 3)
    if len(p_O) > hand.fingers:
        raise ValueError(f"{len(p_O)} contacts but the hand has {hand.fingers} fingers")
    X_WO = np.eye(4) if X_WO is None else np.asarray(X_WO, dtype=np.float64)
    p_W = p_O @ X_WO[:3, :3].T + X_WO[:3, 3]
    out_W = -(n_in_O @ X_WO[:3, :3].T)
    X_WH, assign, sols = _palm(hand, palm, X_WO, p_W, out_W)
    watch = _Watch()
    with Session() as s:
        table = spawn_table(s, 0.3)
        _floor(s)
        body = spawn(s, spec, X_WO)
        X_start = s.pose(body)  # pybullet's base frame (it may sit off the object frame)
        h = load_hand(s, hand, X_WH)
        weight = spec.mass * abs(SETTINGS["gravity"])
        control = _close_fingers(s, h, body, hand, X_WH, p_W, out_W, assign, sols, cfg,
                                 grip_torque(cfg, hand, weight))
        push = cfg.push_force if cfg.push_force is not None else weight
        phases, t_sim = [], 0.0
        for name, dur, direction in _phases(cfg):
            if name == "hold":
                s.call("removeBody", table)  # release the support
            watch.start_phase()
            counts, forces, t_sim = _run_phase(s, h, body, name, dur, direction, push,
                                               watch, t_sim, control)
            X_end = s.pose(body)
            if name == "close":
                watch.X_ref = X_end
                # the object frame now: the base frame's motion applied to X_WO
                grasp_contacts = tip_contacts(s, h, body,
                                              X_end @ np.linalg.inv(X_start) @ X_WO,
                                              None if spec.pieces else spec)
            X_ref = watch.X_ref
            phases.append({
                "phase": name, "duration_s": dur,
                "tip_contacts_mean": float(np.mean(counts)), "tip_contacts_min": int(min(counts)),
                "normal_force_mean_N": float(np.mean(forces)),
                "displacement_m": float(np.linalg.norm(X_end[:3, 3] - X_ref[:3, 3])),
                "rotation_deg": _rotation_deg(X_ref[:3, :3].T @ X_end[:3, :3]),
                "max_displacement_m": watch.phase_d, "max_rotation_deg": watch.phase_r})
    held = watch.worst_d < cfg.max_displacement and watch.worst_r < cfg.max_rotation_deg
    return TrialResult(
        held=bool(held), max_displacement_m=watch.worst_d, max_rotation_deg=watch.worst_r,
        phases=phases, X_WH=X_WH.tolist(), assignment=[int(a) for a in assign],
        ik_residual_m=float(max(x.residual for x in sols if x is not None)), sim_time_s=t_sim,
        wall_time_s=time.perf_counter() - t_wall, trace=watch.trace, contacts=grasp_contacts)


def _floor(session) -> int:
    """A floor 30 cm below the table: a dropped object comes to rest somewhere."""
    col = session.call("createCollisionShape", session.p.GEOM_PLANE)
    return session.call("createMultiBody", baseMass=0, baseCollisionShapeIndex=col,
                        basePosition=[0, 0, -0.3])


def trial_figure(result: TrialResult, path, title: str = "",
                 config: TrialConfig | None = None):
    """Displacement (mm) and rotation (deg) of the object in the hand frame over the trial,
    phases shaded, the thresholds of the trial's ``config`` dashed; saved as PNG
    atomically."""
    from graspsense.modeling.base.plots import pyplot, save_png

    cfg = config or TrialConfig()
    plt = pyplot()
    tr = result.trace
    t = np.asarray(tr["t"])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    a1.plot(t, 1e3 * np.asarray(tr["displacement_m"]), color="C0")
    a1.axhline(1e3 * cfg.max_displacement, color="C3", ls="--", lw=1)
    a1.set_ylabel("displacement (mm)")
    a2.plot(t, tr["rotation_deg"], color="C1")
    a2.axhline(cfg.max_rotation_deg, color="C3", ls="--", lw=1)
    a2.set_ylabel("rotation (deg)")
    a2.set_xlabel("time (s)")
    phases = tr["phase"]
    for k, name in enumerate(dict.fromkeys(phases)):
        sel = t[[i for i, p in enumerate(phases) if p == name]]
        for ax in (a1, a2):
            ax.axvspan(sel.min(), sel.max(), color=f"C{k % 10}", alpha=0.08)
        a1.text(sel.mean(), a1.get_ylim()[1] * 0.9, name, fontsize=7, ha="center")
    for ax in (a1, a2):
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
    fig.suptitle(title or f"physics trial: {'held' if result.held else 'not held'}")
    return save_png(fig, path)



"""The multifingered hand in the workcell: generated as URDF and loaded into pybullet.

The kinematic model (:class:`HandSpec`, forward kinematics, Jacobians, IK, palm poses) is
:mod:`modeling.hand`, shared with the planner; it is re-exported here.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

from graspsense.modeling.hand import (
    HandSpec,
    IKResult,
    finger_base,
    fk,
    ik_finger,
    jacobian,
    palm_pose_for,
    solve_hand,
)

__all__ = ["HandSpec", "IKResult", "hand_urdf", "load_hand", "finger_base", "fk", "jacobian",
           "ik_finger", "solve_hand", "palm_pose_for", "LoadedHand"]


def hand_urdf(spec: HandSpec) -> str:
    """URDF text of the hand (a fixed-base palm disc and the fingers)."""
    def inertial(m, r):
        i = 0.4 * m * r * r
        return (f'<inertial><mass value="{m}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" '
                f'ixy="0" ixz="0" iyz="0"/></inertial>')

    parts = ['<?xml version="1.0"?>', '<robot name="graspsense_hand">',
             f'<link name="palm">{inertial(0.3, 0.04)}'
             f'<visual><geometry><cylinder radius="{spec.palm_radius + 0.01}" length="0.012"/>'
             '</geometry><material name="palm"><color rgba="0.3 0.3 0.35 1"/></material>'
             f'</visual><collision><geometry><cylinder radius="{spec.palm_radius + 0.01}" '
             'length="0.012"/></geometry></collision></link>']
    lo, hi = spec.lower, spec.upper
    for f in range(spec.fingers):
        X = finger_base(spec, f)
        yaw = 2 * np.pi * f / spec.fingers
        parts.append(f'<link name="f{f}_abd">{inertial(0.005, 0.005)}</link>')
        parts.append(
            f'<joint name="f{f}_j0" type="revolute"><parent link="palm"/>'
            f'<child link="f{f}_abd"/><origin xyz="{X[0, 3]} {X[1, 3]} 0" rpy="0 0 {yaw}"/>'
            f'<axis xyz="0 0 1"/><limit lower="{lo[0]}" upper="{hi[0]}" effort='
            f'"{spec.max_torque}" velocity="4"/></joint>')
        prev = f"f{f}_abd"
        offset = 0.0
        for k, length in enumerate(spec.link_lengths, start=1):
            name = f"f{f}_l{k}"
            parts.append(
                f'<link name="{name}">{inertial(0.02, 0.01)}<visual><origin xyz="'
                f'{length / 2} 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="'
                f'{spec.link_radius}" length="{length}"/></geometry><material name="link">'
                '<color rgba="0.7 0.7 0.75 1"/></material></visual><collision><origin xyz='
                f'"{length / 2} 0 0" rpy="0 1.5708 0"/><geometry><cylinder radius="'
                f'{spec.link_radius * 0.8}" length="{length * 0.7}"/></geometry></collision>'
                '</link>')
            parts.append(
                f'<joint name="f{f}_j{k}" type="revolute"><parent link="{prev}"/><child '
                f'link="{name}"/><origin xyz="{offset} 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>'
                f'<limit lower="{lo[k]}" upper="{hi[k]}" effort="{spec.max_torque}" '
                'velocity="4"/></joint>')
            prev, offset = name, length
        parts.append(
            f'<link name="f{f}_tip">{inertial(0.01, spec.tip_radius)}<visual><geometry>'
            f'<sphere radius="{spec.tip_radius}"/></geometry><material name="tip"><color '
            f'rgba="0.2 0.6 0.9 1"/></material></visual><collision><geometry><sphere radius='
            f'"{spec.tip_radius}"/></geometry></collision></link>')
        parts.append(
            f'<joint name="f{f}_tipj" type="fixed"><parent link="{prev}"/><child link='
            f'"f{f}_tip"/><origin xyz="{offset} 0 0" rpy="0 0 0"/></joint>')
    parts.append("</robot>")
    return "\n".join(parts)


@dataclass
class LoadedHand:
    """A hand in a session: body id, joint indices per finger, tip link per finger."""

    body: int
    spec: HandSpec
    joints: list = field(default_factory=list)
    tips: list = field(default_factory=list)


def load_hand(session, spec: HandSpec, X_WH: np.ndarray) -> LoadedHand:
    """Load the hand with a fixed palm at ``X_WH``."""
    from scipy.spatial.transform import Rotation

    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "hand.urdf")
        with open(path, "w") as fh:
            fh.write(hand_urdf(spec))
        body = session.call("loadURDF", path, basePosition=X_WH[:3, 3].tolist(),
                            baseOrientation=Rotation.from_matrix(X_WH[:3, :3]).as_quat()
                            .tolist(), useFixedBase=True)
    names = {}
    for j in range(session.call("getNumJoints", body)):
        info = session.call("getJointInfo", body, j)
        names[info[1].decode()] = j
        # two calls: with collisionMargin in the same call pybullet leaves a link's
        # friction at its default (0.5), and the contacts' friction was 0.4, not 0.8
        session.call("changeDynamics", body, j, collisionMargin=1e-4)
        session.call("changeDynamics", body, j, lateralFriction=1.0, spinningFriction=0.01,
                     rollingFriction=0.001)
    h = LoadedHand(body, spec)
    for f in range(spec.fingers):
        h.joints.append([names[f"f{f}_j{k}"] for k in range(spec.joints_per_finger)])
        h.tips.append(names[f"f{f}_tipj"])
    return h



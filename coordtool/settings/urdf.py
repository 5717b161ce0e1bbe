"""A vendor URDF: the arm chain as a reduced Pinocchio model, the wheels and the mount."""

from __future__ import annotations

import contextlib
import math
import os
import sys
import xml.etree.ElementTree as ET
from collections.abc import Iterator, Mapping
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from coordtool.core.joints import ARM_JOINT_KINDS, joint_kind
from coordtool.errors import BadConfigError

__all__ = ["ReducedArm", "UrdfRobot", "WheelGroups", "find_wheels", "parse_urdf", "reduce_arm"]

# a wheel joint's name has this word and none of the others (casters roll freely)
_WHEEL_WORD = "wheel"
_NOT_WHEEL_WORDS = ("caster", "castor")


@dataclass(frozen=True, slots=True)
class UrdfRobot:
    """A parsed URDF: Pinocchio's whole model (fixed root) and each link's collision radius.

    Attributes:
        name: how to name the file in errors.
        model: every movable joint of the URDF.
        collision_radius_m: link name -> radius of its first cylinder or sphere collision.
        root_link: the URDF's root link (the frame every placement here is expressed in).
    """

    name: str
    model: pin.Model
    collision_radius_m: Mapping[str, float]
    child_link: Mapping[str, str]
    root_link: str


@dataclass(frozen=True, slots=True)
class ReducedArm:
    """The arm: every movable joint from the arm root to the end-effector, the rest locked.

    Attributes:
        model: Pinocchio model of the arm alone, expressed in the arm root frame.
        T_root_arm: (4, 4) the arm root in the URDF root frame, at the locked values.
        locked: (joint, value) of every locked joint, in the URDF's order.
    """

    model: pin.Model
    T_root_arm: np.ndarray
    locked: tuple[tuple[str, float], ...]


@dataclass(frozen=True, slots=True)
class WheelGroups:
    """The drive wheels found in a URDF, by side (sign of y in the URDF root frame).

    Attributes:
        left, right: joint names, front first (1 or 2 each).
        radius_m: wheel radius from the collision geometry (None when it is a mesh).
        track_width_m: distance between the mean left and mean right wheel centres.
        wheelbase_m: front-to-rear distance for 4 wheels (None for 2).
        centre_m: (3,) mid-point of the wheel centres in the URDF root frame; the base
            frame is there, lowered by the wheel radius to the ground, with the root's axes.
        speed_limit_rad_s: the smallest velocity limit of the wheel joints (None if unset).
    """

    left: tuple[str, ...]
    right: tuple[str, ...]
    radius_m: float | None
    track_width_m: float
    wheelbase_m: float | None
    centre_m: tuple[float, float, float]
    speed_limit_rad_s: float | None


@contextlib.contextmanager
def _quiet_stderr() -> Iterator[None]:
    """File descriptor 2 to /dev/null: urdfdom's C++ parser prints its errors there."""
    sys.stderr.flush()
    saved = os.dup(2)
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(devnull)


def parse_urdf(text: str, name: str) -> UrdfRobot:
    """Parse a URDF's text (no mesh is loaded).

    Raises:
        BadConfigError: naming the file when it is not a valid URDF.
    """
    try:
        root = ET.fromstring(text)  # first: bad XML is refused before the C++ parser sees it
        with _quiet_stderr():
            model = pin.buildModelFromXML(text)
    except (RuntimeError, ValueError, ET.ParseError) as err:
        detail = " ".join(str(err).split())
        raise BadConfigError(f"{name}: not a valid URDF ({detail})") from err
    radius: dict[str, float] = {}
    for link in root.iter("link"):
        for geometry in link.iterfind("collision/geometry"):
            shape = geometry.find("cylinder")
            shape = geometry.find("sphere") if shape is None else shape
            value = None if shape is None else shape.get("radius")
            if value is not None and link.get("name") not in radius:
                try:
                    radius[str(link.get("name"))] = float(value)
                except ValueError as err:
                    raise BadConfigError(
                        f"{name}: link {link.get('name')}: collision radius {value!r}; "
                        "expected a number"
                    ) from err
    child = {
        str(j.get("name")): str(j.find("child").get("link"))  # type: ignore[union-attr]
        for j in root.iter("joint")
        if j.find("child") is not None
    }
    return UrdfRobot(name, model, radius, child, model.frames[1].name)


def _joint_id(robot: UrdfRobot, joint: str, where: str) -> int:
    if not robot.model.existJointName(joint):
        movable = ", ".join(robot.model.names[1:])
        raise BadConfigError(
            f"{where}: {joint!r} is not a movable joint of {robot.name}; movable joints are "
            f"{movable}"
        )
    return int(robot.model.getJointId(joint))


def _frame_joint(robot: UrdfRobot, frame: str, key: str, where: str) -> int:
    model = robot.model
    if not model.existFrame(frame):
        frames = ", ".join(f.name for f in model.frames if f.type == pin.FrameType.BODY)
        raise BadConfigError(
            f"{where}: {key} {frame!r} is not a frame of {robot.name}; its links are {frames}"
        )
    return int(model.frames[model.getFrameId(frame)].parentJoint)


def _lock_configuration(model: pin.Model, jid: int, value: float | None, where: str) -> np.ndarray:
    """Pinocchio's configuration (nq of the joint) of a joint locked at value."""
    joint = model.joints[jid]
    kind = joint_kind(joint.shortname())
    name = model.names[jid]
    if kind == "continuous":
        angle = 0.0 if value is None else value
        return np.array([math.cos(angle), math.sin(angle)])
    if kind is None:
        if value is not None:
            raise BadConfigError(
                f"{where}: locked joint {name!r} is a {joint.shortname()}; only revolute, "
                "continuous and prismatic joints take a value"
            )
        return np.asarray(pin.neutral(model)[joint.idx_q : joint.idx_q + joint.nq])
    lo, hi = model.lowerPositionLimit[joint.idx_q], model.upperPositionLimit[joint.idx_q]
    if value is None:
        return np.array([0.0 if lo <= 0.0 <= hi else 0.5 * (lo + hi)])
    if not lo <= value <= hi:
        raise BadConfigError(
            f"{where}: locked joint {name!r} = {value}: outside its limits [{lo:g}, {hi:g}]"
        )
    return np.array([value])


def reduce_arm(
    robot: UrdfRobot,
    ee_frame: str,
    arm_root: str | None,
    locked: Mapping[str, float],
    where: str,
) -> ReducedArm:
    """The arm chain of a URDF as its own model (Pinocchio's buildReducedModel).

    Every movable joint on the path from ``arm_root`` (default: the URDF's root link) to
    ``ee_frame`` is an arm joint unless it is in ``locked``; every other joint is locked
    at its value in ``locked``, else at zero, or the middle of its limits when zero is
    outside them (continuous joints at angle zero).

    Raises:
        BadConfigError: naming the frame or joint at fault and what to do.
    """
    model = robot.model
    for name in locked:
        _joint_id(robot, name, f"{where} [locked]")
    ee_joint = _frame_joint(robot, ee_frame, "ee_frame", where)
    path = [int(j) for j in model.supports[ee_joint]][1:]
    root_joint = 0
    if arm_root is not None:
        root_joint = _frame_joint(robot, arm_root, "arm_root", where)
        if root_joint and root_joint not in path:
            raise BadConfigError(
                f"{where}: arm_root {arm_root!r} is not on the chain from the root link "
                f"{robot.root_link!r} to ee_frame {ee_frame!r}"
            )
    upstream = {int(j) for j in model.supports[root_joint]}
    arm_ids = [j for j in path if j not in upstream and model.names[j] not in locked]
    for jid in arm_ids:
        if joint_kind(model.joints[jid].shortname()) is None:
            raise BadConfigError(
                f"{where}: arm joint {model.names[jid]!r} is a {model.joints[jid].shortname()}; "
                f"expected one of {', '.join(ARM_JOINT_KINDS)}: lock it ([locked] "
                f"{model.names[jid]} = VALUE) or choose another arm_root"
            )
    if not arm_ids:
        raise BadConfigError(
            f"{where}: no movable joint between arm_root {arm_root or robot.root_link!r} and "
            f"ee_frame {ee_frame!r}"
        )
    q_ref = pin.neutral(model)
    lock_ids: list[int] = []
    values: list[tuple[str, float]] = []
    for jid in range(1, model.njoints):
        if jid in arm_ids:
            continue
        joint, name = model.joints[jid], model.names[jid]
        conf = _lock_configuration(model, jid, locked.get(name), f"{where} [locked]")
        q_ref[joint.idx_q : joint.idx_q + joint.nq] = conf
        lock_ids.append(jid)
        if joint_kind(joint.shortname()) is not None:
            kind = joint_kind(joint.shortname())
            values.append(
                (name, float(math.atan2(conf[1], conf[0]) if kind == "continuous" else conf[0]))
            )
    data = model.createData()
    pin.framesForwardKinematics(model, data, q_ref)
    root_frame = robot.root_link if arm_root is None else arm_root
    T_root_arm = np.asarray(data.oMf[model.getFrameId(root_frame)].homogeneous).copy()
    arm = pin.buildReducedModel(model, lock_ids, q_ref)
    _reexpress(arm, model, pin.SE3(T_root_arm).inverse())
    return ReducedArm(arm, T_root_arm, tuple(values))


def _reexpress(arm: pin.Model, full: pin.Model, M_arm_root: pin.SE3) -> None:
    """Move the arm model's universe to the arm root; repair locked joints' frame parents."""
    for jid in range(1, arm.njoints):
        if arm.parents[jid] == 0:
            arm.jointPlacements[jid] = M_arm_root * arm.jointPlacements[jid]
    for i in range(1, arm.nframes):
        frame = arm.frames[i]
        if frame.parentJoint == 0:
            frame.placement = M_arm_root * frame.placement
        if frame.parentFrame == i:  # buildReducedModel leaves a locked joint's frame its own parent
            parent = full.frames[full.frames[full.getFrameId(frame.name)].parentFrame].name
            frame.parentFrame = arm.getFrameId(parent)
        arm.frames[i] = frame


def find_wheels(robot: UrdfRobot, names: tuple[str, ...] | None, where: str) -> WheelGroups | None:
    """The drive wheels: joints named like wheels (or ``names``), grouped by the sign of y.

    Returns:
        None when the URDF has no wheel joint and no names are given.

    Raises:
        BadConfigError: naming the joints when they are not 2 or 4, or a side is empty.
    """
    model = robot.model
    if names is None:
        names = tuple(
            n
            for n in model.names[1:]
            if _WHEEL_WORD in n.lower() and not any(w in n.lower() for w in _NOT_WHEEL_WORDS)
        )
        if not names:
            return None
    ids = [_joint_id(robot, n, f"{where} [base] wheel_joints") for n in names]
    if len(ids) not in (2, 4):
        raise BadConfigError(
            f"{where}: found wheel joints {', '.join(names)}; expected 2 or 4: name them in "
            "[base] wheel_joints, or set wheel_radius_m, track_width_m and [mount]"
        )
    data = model.createData()
    pin.forwardKinematics(model, data, pin.neutral(model))
    centre = {
        n: np.asarray(data.oMi[j].translation).copy() for n, j in zip(names, ids, strict=True)
    }
    left = sorted((n for n in names if centre[n][1] > 0), key=lambda n: -centre[n][0])
    right = sorted((n for n in names if centre[n][1] < 0), key=lambda n: -centre[n][0])
    if len(left) != len(right):
        raise BadConfigError(
            f"{where}: wheel joints left {left or 'none'} and right {right or 'none'} (by the "
            "sign of y): expected as many on each side"
        )
    y_left = float(np.mean([centre[n][1] for n in left]))
    y_right = float(np.mean([centre[n][1] for n in right]))
    mid = np.mean([centre[n] for n in names], axis=0)
    radii = [robot.collision_radius_m.get(robot.child_link.get(n, ""), math.nan) for n in names]
    radius = float(np.mean(radii)) if all(math.isfinite(r) for r in radii) else None
    limits = [float(model.velocityLimit[model.joints[j].idx_v]) for j in ids]
    wheelbase = float(abs(centre[left[0]][0] - centre[left[1]][0])) if len(left) == 2 else None
    return WheelGroups(
        left=tuple(left),
        right=tuple(right),
        radius_m=radius,
        track_width_m=y_left - y_right,
        wheelbase_m=wheelbase,
        centre_m=(float(mid[0]), float(mid[1]), float(mid[2])),
        speed_limit_rad_s=min(limits) if all(v > 0 for v in limits) else None,
    )

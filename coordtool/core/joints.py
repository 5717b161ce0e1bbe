"""The arm's joints: revolute, continuous or prismatic; one coordinate each; their limits."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
import pinocchio as pin

from coordtool.core.settings import JointLimit
from coordtool.errors import BadConfigError

__all__ = ["ARM_JOINT_KINDS", "ArmJoints", "JointKind", "joint_kind"]

JointKind = Literal["revolute", "continuous", "prismatic"]
ARM_JOINT_KINDS: tuple[JointKind, ...] = ("revolute", "continuous", "prismatic")

# Pinocchio's joint model names (JointModel.shortname()) of each kind
_KIND_OF: dict[str, JointKind] = {
    **dict.fromkeys(
        ("JointModelRX", "JointModelRY", "JointModelRZ", "JointModelRevoluteUnaligned"),
        "revolute",
    ),
    **dict.fromkeys(
        (
            "JointModelRUBX",
            "JointModelRUBY",
            "JointModelRUBZ",
            "JointModelRevoluteUnboundedUnaligned",
        ),
        "continuous",
    ),
    **dict.fromkeys(
        ("JointModelPX", "JointModelPY", "JointModelPZ", "JointModelPrismaticUnaligned"),
        "prismatic",
    ),
}


def joint_kind(shortname: str) -> JointKind | None:
    """The kind of a Pinocchio joint model (``JointModelRZ`` ...), None if not an arm joint."""
    return _KIND_OF.get(shortname)


@dataclass(frozen=True, slots=True)
class ArmJoints:
    """The arm's joints in chain order, one coordinate q_i each (angle [rad] or length [m]).

    A continuous joint is an unbounded angle (limits -inf, inf); Pinocchio holds it as
    (cos q_i, sin q_i) (nq 2, nv 1), which ``configuration`` makes.

    Attributes:
        names, kinds: per joint.
        q_min, q_max: (n,) position limits; qd_max: (n,) velocity limits (> 0).
        idx_q: (n,) index of each joint's first configuration entry in Pinocchio's q.
        nq: size of Pinocchio's configuration.
    """

    names: tuple[str, ...]
    kinds: tuple[JointKind, ...]
    q_min: np.ndarray
    q_max: np.ndarray
    qd_max: np.ndarray
    idx_q: tuple[int, ...]
    nq: int

    @classmethod
    def of_model(cls, model: pin.Model, overrides: Sequence[JointLimit], where: str) -> ArmJoints:
        """The joints of an arm model, with the limits of the robot TOML where it sets them.

        Raises:
            BadConfigError: naming the joint whose type, limit or override is wrong.
        """
        names = tuple(str(n) for n in model.names[1:])
        by_name = {o.name: o for o in overrides}
        for name in by_name:
            if name not in names:
                raise BadConfigError(
                    f"{where} [joints.{name}]: not an arm joint; arm joints are {', '.join(names)}"
                )
        kinds: list[JointKind] = []
        lo, hi, vel, idx = [], [], [], []
        for jid, name in enumerate(names, start=1):
            joint = model.joints[jid]
            kind = joint_kind(joint.shortname())
            if kind is None:
                raise BadConfigError(
                    f"{where}: arm joint {name!r} is a {joint.shortname()}; expected one of "
                    f"{', '.join(ARM_JOINT_KINDS)} (lock it in [locked])"
                )
            kinds.append(kind)
            idx.append(int(joint.idx_q))
            unbounded = kind == "continuous"
            q0 = -math.inf if unbounded else float(model.lowerPositionLimit[joint.idx_q])
            q1 = math.inf if unbounded else float(model.upperPositionLimit[joint.idx_q])
            v = float(model.velocityLimit[joint.idx_v])
            o = by_name.get(name)
            if o is not None:
                q0 = q0 if o.lower is None else o.lower
                q1 = q1 if o.upper is None else o.upper
                v = v if o.velocity is None else o.velocity
            if not q0 < q1:
                raise BadConfigError(
                    f"{where}: joint {name!r} limits [{q0:g}, {q1:g}]: expected lower < upper "
                    f"(set [joints.{name}] lower and upper)"
                )
            if not (v > 0 and math.isfinite(v)):
                raise BadConfigError(
                    f"{where}: joint {name!r} has no velocity limit ({v:g}): set "
                    f"[joints.{name}] velocity"
                )
            lo.append(q0)
            hi.append(q1)
            vel.append(v)
        return cls(
            names, tuple(kinds), np.array(lo), np.array(hi), np.array(vel), tuple(idx), model.nq
        )

    @property
    def n(self) -> int:
        """Number of joints (= Pinocchio's nv)."""
        return len(self.names)

    @property
    def has_continuous(self) -> bool:
        """Whether Pinocchio's configuration differs from q (a continuous joint)."""
        return self.nq != self.n

    def configuration(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration (nq,) of joint coordinates q (n,)."""
        if not self.has_continuous:
            return q
        out = np.empty(self.nq)
        for i, (kind, k) in enumerate(zip(self.kinds, self.idx_q, strict=True)):
            if kind == "continuous":
                out[k], out[k + 1] = math.cos(q[i]), math.sin(q[i])
            else:
                out[k] = q[i]
        return out

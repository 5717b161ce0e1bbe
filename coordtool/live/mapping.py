"""SpaceMouse axes to an end-effector twist, the way ROS's spacenav_node maps them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from coordtool.errors import BadConfigError
from coordtool.live.protocol import MotionEvent

__all__ = ["AxisMapper", "SpacenavMapping", "normalised_axes"]


@dataclass(frozen=True, slots=True)
class SpacenavMapping:
    """How device axes become a twist (spacenav_node's parameters, same names).

    Attributes:
        full_scale: device units of a full deflection (axes are divided by it).
        linear_scale: (3,) m/s per unit of normalised translation x, y, z. spacenav_node's
            default is 1; coordtool's is the slower 0.1 that `replay` assumes for Joy logs.
        angular_scale: (3,) rad/s per unit of normalised rotation (replay's 0.3).
        zero_when_static: zero the twist when the device is idle.
        static_timeout_s: no motion event for this long means idle (spacenav_node counts
            30 empty polls of about 1 ms; a time works at any control rate).
        static_trans_deadband, static_rot_deadband: when idle and zero_when_static is
            false, the translation (rotation) is zeroed only if every normalised
            component is below this.
    """

    full_scale: float = 512.0
    linear_scale: tuple[float, float, float] = (0.1, 0.1, 0.1)
    angular_scale: tuple[float, float, float] = (0.3, 0.3, 0.3)
    zero_when_static: bool = True
    static_timeout_s: float = 0.1
    static_trans_deadband: float = 0.1
    static_rot_deadband: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.full_scale) and self.full_scale >= 1e-10):
            raise BadConfigError(
                f"spacenav.full_scale = {self.full_scale}: expected a positive number"
            )
        for name in ("linear_scale", "angular_scale"):
            value = getattr(self, name)
            if len(value) != 3 or not all(math.isfinite(v) for v in value):
                raise BadConfigError(f"spacenav.{name} = {value}: expected 3 finite numbers")
        if not (math.isfinite(self.static_timeout_s) and self.static_timeout_s > 0):
            raise BadConfigError(
                f"spacenav.static_timeout_s = {self.static_timeout_s}: expected seconds > 0"
            )
        for name in ("static_trans_deadband", "static_rot_deadband"):
            value = getattr(self, name)
            if not 0.0 <= value <= 1.0:
                raise BadConfigError(f"spacenav.{name} = {value}: expected a value in [0, 1]")

    @property
    def scale(self) -> np.ndarray:
        """(6,) linear then angular scale."""
        return np.array([*self.linear_scale, *self.angular_scale], dtype=float)


def normalised_axes(event: MotionEvent, full_scale: float) -> np.ndarray:
    """(6,) spacenav_node's normalised axes: lin = (z, -x, y), ang = (rz, -rx, ry) / full_scale."""
    return (
        np.array([event.z, -event.x, event.y, event.rz, -event.rx, event.ry], dtype=float)
        / full_scale
    )


class AxisMapper:
    """The latest motion event, as normalised axes and a twist, with idle zeroing."""

    def __init__(self, mapping: SpacenavMapping) -> None:
        self.mapping = mapping
        self._scale = mapping.scale
        self._axes = np.zeros(6)
        self._t_motion_s = -math.inf

    def motion(self, event: MotionEvent, t_s: float) -> None:
        """Take a motion event received at t_s [s]."""
        self._axes = normalised_axes(event, self.mapping.full_scale)
        self._t_motion_s = t_s

    def axes(self, t_s: float) -> np.ndarray:
        """(6,) normalised axes at t_s, zeroed as spacenav_node does once the device is idle."""
        m = self.mapping
        if t_s - self._t_motion_s <= m.static_timeout_s + 1e-9:  # step times are floats
            return self._axes.copy()
        out = self._axes.copy()
        if m.zero_when_static or np.all(np.abs(out[:3]) < m.static_trans_deadband):
            out[:3] = 0.0
        if m.zero_when_static or np.all(np.abs(out[3:]) < m.static_rot_deadband):
            out[3:] = 0.0
        return out

    def twist(self, axes: np.ndarray) -> np.ndarray:
        """(6,) [v (m/s); omega (rad/s)] of normalised axes."""
        return axes * self._scale

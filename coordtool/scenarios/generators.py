"""Operator command streams: a constant twist (Fig. 4) and a seeded spaceball operator (Fig. 5)."""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np

from coordtool.core.commands import Commands, CommandStream, GeneratedCommands
from coordtool.core.hand import HandTwists
from coordtool.errors import BadConfigError

__all__ = ["GENERATORS", "ConstantCommands", "SpaceballCommands", "generate"]


@dataclass(frozen=True, slots=True)
class ConstantCommands:
    """One twist [vx vy vz wx wy wz] (m/s, rad/s, world-aligned) for the whole session."""

    twist: tuple[float, float, float, float, float, float] = (0.0, 0.08, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True)
class SpaceballCommands:
    """A seeded operator moving a spaceball: motion segments, holds, sudden changes.

    Attributes:
        max_speed_mps: translation speed of a motion segment, at most.
        max_rate_rad_s: rotation rate of a motion segment, at most (yaw; roll and pitch
            get a third of it).
        segment_s: (shortest, longest) duration of one segment.
        hold_probability: chance that a segment is a hold (the ball released).
        hand_tau_s: time constant with which the hand reaches a new command.
        max_z_m, max_tilt_rad: bands the end-effector height and tilt are kept in.
        deadband: twist norm below which a released ball reads exactly zero.
    """

    max_speed_mps: float = 0.12
    max_rate_rad_s: float = 0.3
    segment_s: tuple[float, float] = (0.6, 3.0)
    hold_probability: float = 0.25
    hand_tau_s: float = 0.08
    max_z_m: float = 0.15
    max_tilt_rad: float = 0.3
    deadband: float = 1e-4

    def __post_init__(self) -> None:
        lo, hi = self.segment_s
        if not (0 < lo <= hi):
            raise BadConfigError(f"commands.segment_s = {self.segment_s}: expected 0 < min <= max")
        if not (0.0 <= self.hold_probability < 1.0):
            raise BadConfigError(
                f"commands.hold_probability = {self.hold_probability}: expected [0, 1)"
            )
        for name in ("max_speed_mps", "max_rate_rad_s", "hand_tau_s", "max_z_m", "max_tilt_rad"):
            if not getattr(self, name) > 0:
                raise BadConfigError(f"commands.{name} = {getattr(self, name)}: expected > 0")


def _grid(duration_s: float, rate_hz: float) -> np.ndarray:
    return np.arange(max(1, math.ceil(duration_s * rate_hz - 1e-9))) / rate_hz


def constant(spec: ConstantCommands, duration_s: float, rate_hz: float, seed: int) -> CommandStream:
    """The same twist from t = 0 to duration_s."""
    del rate_hz, seed  # one sample holds for the whole session
    return CommandStream(np.zeros(1), np.array([spec.twist], dtype=float), duration_s)


def spaceball(
    spec: SpaceballCommands, duration_s: float, rate_hz: float, seed: int
) -> GeneratedCommands:
    """Seeded operator-like 6-D commands sampled at rate_hz over [0, duration_s).

    Segment after segment (each from the first sample at or past the previous one's end),
    a hold or a random target twist; the hand follows it (core.hand.HandTwists:
    made block by block when the loop and the log ask for them, not held).
    """
    rng = np.random.default_rng(seed)
    t = _grid(duration_s, rate_hz)
    dt = 1.0 / rate_hz
    smooth = 1.0 - math.exp(-dt / spec.hand_tau_s)
    starts: list[int] = []
    targets: list[np.ndarray] = []
    i = 0
    while i < t.size:  # the draws of each segment, in the order of a sample loop's
        seg_end = t[i] + rng.uniform(*spec.segment_s)
        if starts and rng.random() < spec.hold_probability:
            target = np.zeros(6)
        else:
            direction = rng.normal(size=3) * (1.0, 1.0, 0.4)
            direction /= np.linalg.norm(direction)
            target = np.empty(6)
            target[:3] = direction * spec.max_speed_mps * rng.uniform(0.25, 1.0)
            target[3:5] = rng.uniform(-1, 1, 2) * spec.max_rate_rad_s / 3.0
            target[5] = rng.uniform(-1, 1) * spec.max_rate_rad_s
        starts.append(i)
        targets.append(target)
        # the next segment from the first later sample t >= seg_end: a later one, even where
        # t[i] + a segment shorter than t[i]'s rounding is t[i] itself
        i = max(i + 1, int(np.searchsorted(t, seg_end, side="left")))
    bands = (spec.max_z_m, spec.max_tilt_rad, spec.max_tilt_rad)
    hand = HandTwists(np.array(starts), np.array(targets), t.size, smooth, dt, bands, spec.deadband)
    return GeneratedCommands(t, hand, duration_s)


Generator = Callable[[Any, float, float, int], Commands]

GENERATORS: Mapping[str, tuple[type, Generator]] = MappingProxyType(
    {"constant": (ConstantCommands, constant), "spaceball": (SpaceballCommands, spaceball)}
)


def generate(spec: object, duration_s: float, rate_hz: float, seed: int) -> Commands:
    """The command stream of a generator settings object (ConstantCommands, ...)."""
    for cls, fn in GENERATORS.values():
        if isinstance(spec, cls):
            return fn(spec, duration_s, rate_hz, seed)
    raise BadConfigError(f"commands: unknown generator settings {type(spec).__name__}")

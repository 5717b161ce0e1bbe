"""Fit the plant's lags and turning efficiency, and find blockages, from logged velocities
(identify_recording: of a recording's joint states and base pose)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.plant import saturate
from coordtool.core.settings import PlantSettings
from coordtool.logs import Recording
from coordtool.replay.base_pose import WHEEL_FRAME
from coordtool.replay.lagfit import (
    MIN_BLOCK_S,
    Channel,
    coarse_blocks,
    predicted_travel,
    profile,
    refine_blocks,
    refine_tau,
    tau_interval,
)

__all__ = [
    "ALLOWED",
    "MIN_BLOCK_S",
    "ArmSamples",
    "BaseSamples",
    "FittedValue",
    "IdentifiedPlant",
    "identify_plant",
    "identify_recording",
]

# The ranges PlantSettings accepts (coordtool.core.settings): a fit outside is clamped to them.
ALLOWED: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"tau_base_s": (0.3, 1.0), "turning_efficiency": (0.7, 1.0), "tau_arm_s": (0.01, 0.05)}
)
# sqrt(sum of squared predicted rates) / residual RMS: how many noise levels the commanded
# motion stands out by; below this the log cannot tell the lag.
MIN_SIGNAL = 8.0
MAX_GAIN_HALF_WIDTH = 0.25  # a turning efficiency known worse than this is not identified
# A blockage: the unblocked model moves more than this many noise levels over it and the
# measurement less than this fraction of that.
BLOCK_SIGMAS, BLOCK_FRACTION = 5.0, 0.3
CONFIDENCE_PERIOD_S = 0.2  # measurements this far apart for the confidence computations


@dataclass(frozen=True, slots=True)
class BaseSamples:
    """Commanded wheel speeds and the measured base pose.

    Attributes:
        t_cmd_s: (K,) command times [s]; each command holds until the next.
        wheel_cmd: (K, 2) commanded left, right wheel speeds [rad/s].
        t_s: (M,) pose times [s].
        pose: (M, 3) measured x [m], y [m], theta [rad] (unwrapped), world.
        wheel_radius_m, track_width_m: the base geometry; wheel_limit_rad_s: saturation.
        turning_known: the pose's turning comes from the wheels through an assumed
            turning efficiency (wheel odometry), so the efficiency cannot be fitted.
    """

    t_cmd_s: np.ndarray
    wheel_cmd: np.ndarray
    t_s: np.ndarray
    pose: np.ndarray
    wheel_radius_m: float
    track_width_m: float
    wheel_limit_rad_s: float
    turning_known: bool = False


@dataclass(frozen=True, slots=True)
class ArmSamples:
    """Commanded and measured arm joints on one time base.

    Attributes:
        t_s: (N,) sample times [s]; each command holds until the next sample.
        q: (N, n) measured joints [rad].
        qd_cmd: (N, n) commanded joint velocities [rad/s].
        qd_max: (n,) joint velocity limits [rad/s] (saturation).
    """

    t_s: np.ndarray
    q: np.ndarray
    qd_cmd: np.ndarray
    qd_max: np.ndarray


@dataclass(frozen=True, slots=True)
class FittedValue:
    """One identified parameter: the best fit, the value used (clamped), its confidence.

    Attributes:
        name: the PlantSettings field.
        fit: the best fit; value: it clamped to [lo, hi].
        interval: approximate 95 % interval of the fit; None when not identifiable.
        why: why the log cannot tell the value (empty when it can).
    """

    name: str
    fit: float
    value: float
    lo: float
    hi: float
    interval: tuple[float, float] | None = None
    why: str = ""

    @property
    def identifiable(self) -> bool:
        """Whether the log determines the value (else the plant's default is kept)."""
        return not self.why

    @property
    def clamped(self) -> bool:
        """Whether the fit fell outside the allowed range."""
        return self.value != self.fit

    def describe(self) -> str:
        """One line, e.g. ``tau_base_s = 0.502 (fit, 95 % interval 0.49-0.51)``."""
        if not self.identifiable:
            return f"{self.name}: not identifiable from this log ({self.why}); default kept"
        conf = (
            ""
            if self.interval is None
            else (f", 95 % interval {self.interval[0]:.3g}-{self.interval[1]:.3g}")
        )
        if self.clamped:
            return (
                f"{self.name} = {self.value:.4g} (fit {self.fit:.4g}{conf}, clamped to "
                f"[{self.lo:g}, {self.hi:g}])"
            )
        return f"{self.name} = {self.value:.4g} (fit{conf})"


@dataclass(frozen=True, slots=True)
class IdentifiedPlant:
    """What a log says about its plant; None where the log could not tell.

    Attributes:
        tau_base_s, turning_efficiency, tau_arm_s: the fits (identifiable or not).
        blocks: blockages found (commanded to move, and not moving for > MIN_BLOCK_S),
            in the log's time.
        notes: what could not be fitted and why.
    """

    tau_base_s: FittedValue | None
    turning_efficiency: FittedValue | None
    tau_arm_s: FittedValue | None
    blocks: tuple[BlockEvent, ...]
    notes: tuple[str, ...]

    def fitted(self) -> tuple[FittedValue, ...]:
        """The parameters the log determines."""
        vals = (self.tau_base_s, self.turning_efficiency, self.tau_arm_s)
        return tuple(v for v in vals if v is not None and v.identifiable)

    def apply(self, plant: PlantSettings) -> PlantSettings:
        """The plant with the identifiable parameters in place of its own."""
        values: dict[str, float] = {v.name: v.value for v in self.fitted()}
        return replace(plant, **values)  # type: ignore[arg-type]  # names are float fields

    def lines(self) -> tuple[str, ...]:
        """What was fitted (or not), one line each, for the CLI to print."""
        vals = (self.tau_base_s, self.turning_efficiency, self.tau_arm_s)
        out = [f"identified {v.describe()}" for v in vals if v is not None]
        out += [
            f"identified block {b.target.value}:{b.start_s:.2f}-{b.end_s:.2f}" for b in self.blocks
        ]
        return (*out, *(f"identify: {n}" for n in self.notes))


def _base_channel(b: BaseSamples) -> Channel:
    u = np.array([saturate(row, b.wheel_limit_rad_s) for row in b.wheel_cmd])
    r, W = b.wheel_radius_m, b.track_width_m
    cmd = np.column_stack([r * (u[:, 0] + u[:, 1]) / 2, r * (u[:, 1] - u[:, 0]) / W])
    x, y, th = b.pose.T
    mid = (th[1:] + th[:-1]) / 2
    dd = np.diff(x) * np.cos(mid) + np.diff(y) * np.sin(mid)
    d = np.concatenate([[0.0], np.cumsum(dd)])
    return Channel(b.t_cmd_s, cmd, b.t_s, np.column_stack([d, th]))


def _arm_channel(a: ArmSamples) -> Channel:
    u = np.array([saturate(row, a.qd_max) for row in a.qd_cmd])
    return Channel(a.t_s, u, a.t_s, a.q)


_TARGETS: Mapping[BlockTarget, tuple[str, ...]] = MappingProxyType(
    {BlockTarget.BASE: ("tau_base_s", "turning_efficiency"), BlockTarget.ARM: ("tau_arm_s",)}
)


def _fitted(
    name: str, fit: float, interval: tuple[float, float] | None = None, why: str = ""
) -> FittedValue:
    lo, hi = ALLOWED[name]
    return FittedValue(name, fit, float(np.clip(fit, lo, hi)), lo, hi, interval, why)


def _real(
    ch: Channel, block: tuple[float, float], tau: float, gains: np.ndarray, noise: np.ndarray
) -> bool:
    """Whether a candidate is a blockage: the model moves clearly, the robot hardly."""
    a, b = block
    pred = predicted_travel(ch, tau, gains, a, b)
    meas = np.array([np.interp(b, ch.t, p) - np.interp(a, ch.t, p) for p in ch.pos.T])
    moving = np.abs(pred) > BLOCK_SIGMAS * noise
    return bool(
        moving.any() and np.all(np.abs(meas[moving]) < BLOCK_FRACTION * np.abs(pred[moving]))
    )


def _identify(
    ch: Channel, target: BlockTarget, free_gain: np.ndarray, gain_known: bool
) -> tuple[list[FittedValue], list[tuple[float, float]], list[str]]:
    """(fits, blockages, notes) of one channel."""
    names = _TARGETS[target]
    coarse = coarse_blocks(ch, target)
    tau, gains = refine_tau(ch, coarse, free_gain)
    found = refine_blocks(ch, coarse, tau, gains) if coarse else []
    found = [(a, b) for a, b in found if b - a >= MIN_BLOCK_S]
    sparse = ch.every(CONFIDENCE_PERIOD_S)
    prof = profile(sparse, found, free_gain, np.array([tau]))
    snr = np.sqrt(prof.signal[0] / np.maximum(prof.resid_var[0], 1e-300))
    full = profile(ch, found, free_gain, np.array([tau]))
    # a rate residual over one interval is a travel residual of that much
    travel_noise = np.sqrt(full.resid_var[0]) * float(np.median(np.diff(ch.t)))
    notes: list[str] = []
    if snr.max() < MIN_SIGNAL:
        why = (
            f"the {target.value} hardly moved: its commanded motion stands out by "
            f"{snr.max():.2g} noise levels, {MIN_SIGNAL:g} needed"
        )
        fits = [
            _fitted(n, tau if i == 0 else float(gains[1]), None, why) for i, n in enumerate(names)
        ]
        if found:
            notes.append(f"{target.value}: no blockage reported, as the log cannot tell")
        return fits, [], notes
    real = [blk for blk in found if _real(ch, blk, tau, gains, travel_noise)]
    if len(real) < len(found):
        notes.append(
            f"{target.value}: {len(found) - len(real)} still interval(s) not reported as "
            "blockages: the robot was not commanded to move clearly there"
        )
    if found:  # refit without the blockages kept
        tau, gains = refine_tau(ch, real, free_gain)
    interval = tau_interval(sparse, real, free_gain, tau)
    why = "" if interval is not None else "the fit hardly changes over a factor 3 of the lag"
    fits = [_fitted(names[0], tau, interval, why)]
    if len(names) > 1:
        prof = profile(sparse, real, free_gain, np.array([tau]))
        half = 1.96 * np.sqrt(prof.resid_var[0, 1] / max(prof.signal[0, 1], 1e-300))
        g = float(gains[1])
        if gain_known:
            g_why = "the base pose comes from the wheels through an assumed efficiency"
        elif snr[1] < MIN_SIGNAL or half > MAX_GAIN_HALF_WIDTH:
            g_why = f"the base hardly turned: 95 % interval +-{half:.2g}"
        else:
            g_why = ""
        fits.append(_fitted(names[1], g, None if g_why else (g - half, g + half), g_why))
    return fits, real, notes


def identify_plant(base: BaseSamples | None, arm: ArmSamples | None) -> IdentifiedPlant:
    """Fit tau_b and the turning efficiency from the base, tau_a from the arm; find blockages.

    Candidate blockages (commanded but still for > MIN_BLOCK_S) are left out of the
    fits, their edges refined against the fitted lag model, and kept only where the
    model, unblocked, moves the robot clearly (BLOCK_SIGMAS noise levels) and the
    measurement shows less than BLOCK_FRACTION of that. A channel whose predicted motion
    stands out by less than MIN_SIGNAL noise levels tells nothing: its values are "not identifiable"
    and no blockage is reported on it.

    Args:
        base: commanded wheel speeds and measured base poses; None when the log lacks them.
        arm: commanded and measured joints; None when the log lacks them.
    """
    fits: dict[str, FittedValue] = {}
    blocks: list[BlockEvent] = []
    notes: list[str] = []
    channels = {
        BlockTarget.BASE: None if base is None else (_base_channel(base), [False, True]),
        BlockTarget.ARM: None if arm is None else (_arm_channel(arm), None),
    }
    for target, entry in channels.items():
        if entry is None or entry[0].t.size < 10 or entry[0].t_cmd.size < 10:
            notes.append(
                f"{target.value}: not fitted (the log lacks commanded and measured "
                f"{target.value} velocities); plant defaults kept"
            )
            continue
        ch, free = entry
        free_gain = np.array(free if free is not None else [False] * ch.cmd.shape[1])
        known = base is not None and base.turning_known and target is BlockTarget.BASE
        found_fits, found, found_notes = _identify(ch, target, free_gain, known)
        fits.update({f.name: f for f in found_fits})
        notes += found_notes
        blocks += [BlockEvent(target, max(0.0, s), e) for s, e in found if e > max(0.0, s)]
    return IdentifiedPlant(
        fits.get("tau_base_s"),
        fits.get("turning_efficiency"),
        fits.get("tau_arm_s"),
        tuple(blocks),
        tuple(notes),
    )


def identify_recording(rec: Recording, robot: MobileManipulator) -> IdentifiedPlant:
    """Fit the plant from a recording's commanded (JointState velocity) and measured motion.

    Base: wheel velocities as the commands, the base pose as the measured motion. Arm:
    joint velocities as the commands, joint positions as the measured motion. A part
    whose velocities are missing (NaN) or whose pose is absent is not fitted.
    """
    base = arm = None
    if rec.wheels is not None and rec.base is not None and np.all(np.isfinite(rec.wheels.qd)):
        b = rec.base
        base = BaseSamples(
            rec.wheels.t_s,
            rec.wheels.qd,
            b.t_s,
            np.column_stack([b.x_m, b.y_m, b.theta_rad]),
            robot.wheel_radius,
            robot.track_width,
            robot.wheel_speed_limit,
            turning_known=b.frame_id == WHEEL_FRAME,
        )
    if rec.arm is not None and np.all(np.isfinite(rec.arm.qd)):
        arm = ArmSamples(rec.arm.t_s, rec.arm.q, rec.arm.qd, np.asarray(robot.qd_max, float))
    return identify_plant(base, arm)

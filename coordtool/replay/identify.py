"""Fit the plant's lags and turning efficiency, and find blockages, from logged velocities."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType

import numpy as np

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.plant import saturate
from coordtool.core.settings import PlantSettings

__all__ = [
    "ALLOWED",
    "ArmSamples",
    "BaseSamples",
    "FittedValue",
    "IdentifiedPlant",
    "identify_plant",
]

# The ranges PlantSettings accepts (coordtool.core.settings): a fit outside is clamped to them.
ALLOWED: Mapping[str, tuple[float, float]] = MappingProxyType(
    {"tau_base_s": (0.3, 1.0), "turning_efficiency": (0.7, 0.95), "tau_arm_s": (0.01, 0.05)}
)
_TAU_GRID_S = np.geomspace(0.004, 4.0, 61)
MIN_BLOCK_S = 0.3  # commanded but still for longer than this is a blockage
_REFINE_S = 0.6  # how far a blockage edge is searched around its coarse estimate
_CMD_MIN = {BlockTarget.BASE: 0.01, BlockTarget.ARM: 0.02}  # |v| + |omega|, sum |qd|
_STILL = {BlockTarget.BASE: (0.006, 0.015), BlockTarget.ARM: (0.004,)}  # m/s, rad/s; last repeats
_WINDOW_S = {BlockTarget.BASE: 0.2, BlockTarget.ARM: 0.1}  # speed is averaged over this


@dataclass(frozen=True, slots=True)
class BaseSamples:
    """Commanded wheel speeds and the measured base pose.

    Attributes:
        t_cmd_s: (K,) command times [s]; each command holds until the next.
        wheel_cmd: (K, 2) commanded left, right wheel speeds [rad/s].
        t_s: (M,) pose times [s].
        pose: (M, 3) measured x [m], y [m], theta [rad] (unwrapped), world.
        wheel_radius_m, track_width_m: the base geometry; wheel_limit_rad_s: saturation.
    """

    t_cmd_s: np.ndarray
    wheel_cmd: np.ndarray
    t_s: np.ndarray
    pose: np.ndarray
    wheel_radius_m: float
    track_width_m: float
    wheel_limit_rad_s: float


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
    """One identified parameter: the best fit and the value used (clamped to its range)."""

    name: str
    fit: float
    value: float
    lo: float
    hi: float

    @property
    def clamped(self) -> bool:
        """Whether the fit fell outside the allowed range."""
        return self.value != self.fit

    def describe(self) -> str:
        """One line, e.g. ``tau_base_s = 0.502 (fit)``."""
        if self.clamped:
            return (
                f"{self.name} = {self.value:.4g} (fit {self.fit:.4g} clamped to "
                f"[{self.lo:g}, {self.hi:g}])"
            )
        return f"{self.name} = {self.value:.4g} (fit)"


@dataclass(frozen=True, slots=True)
class IdentifiedPlant:
    """What a log says about its plant; None where the log could not tell.

    Attributes:
        tau_base_s, turning_efficiency, tau_arm_s: the fits.
        blocks: blockages found (commanded but not moving for > MIN_BLOCK_S), in the log's time.
        notes: what could not be fitted and why.
    """

    tau_base_s: FittedValue | None
    turning_efficiency: FittedValue | None
    tau_arm_s: FittedValue | None
    blocks: tuple[BlockEvent, ...]
    notes: tuple[str, ...]

    def fitted(self) -> tuple[FittedValue, ...]:
        """The parameters that were fitted."""
        vals = (self.tau_base_s, self.turning_efficiency, self.tau_arm_s)
        return tuple(v for v in vals if v is not None)

    def apply(self, plant: PlantSettings) -> PlantSettings:
        """The plant with the fitted parameters in place of its own."""
        values: dict[str, float] = {v.name: v.value for v in self.fitted()}
        return replace(plant, **values)  # type: ignore[arg-type]  # names are float fields

    def lines(self) -> tuple[str, ...]:
        """What was fitted, one line each, for the CLI to print."""
        out = [f"identified {v.describe()}" for v in self.fitted()]
        out += [
            f"identified block {b.target.value}:{b.start_s:.2f}-{b.end_s:.2f}" for b in self.blocks
        ]
        return (*out, *(f"identify: {n}" for n in self.notes))


def _fitted(name: str, fit: float) -> FittedValue:
    lo, hi = ALLOWED[name]
    return FittedValue(name, fit, float(np.clip(fit, lo, hi)), lo, hi)


@dataclass(frozen=True, slots=True)
class _Channel:
    """Held velocity commands (K, m) at t_cmd (K,) and measured positions (M, m) at t (M,)."""

    t_cmd: np.ndarray
    cmd: np.ndarray
    t: np.ndarray
    pos: np.ndarray

    def measured_rate(self) -> np.ndarray:
        """(M-1, m) mean velocity over each measurement interval."""
        return np.diff(self.pos, axis=0) / np.diff(self.t)[:, None]

    def predicted_rate(self, taus: np.ndarray, blocked: np.ndarray) -> np.ndarray:
        """(T, M-1, m) mean velocity over each measurement interval for each lag in taus (T,).

        First-order lag, integrated exactly over each held command; a blocked command
        interval does not move and stalls the actuator (state zero), as in the plant.
        """
        dt = np.diff(self.t_cmd)
        w = np.zeros((taus.size, self.cmd.shape[1]))
        cum = np.zeros((self.t_cmd.size, taus.size, self.cmd.shape[1]))
        tau = taus[:, None]
        for k in range(dt.size):
            if blocked[k]:
                w[:] = 0.0
                cum[k + 1] = cum[k]
                continue
            a = np.exp(-dt[k] / tau)
            u = self.cmd[k]
            cum[k + 1] = cum[k] + u * dt[k] + (w - u) * tau * (1.0 - a)
            w = u + (w - u) * a
        at = np.stack(
            [
                np.stack(
                    [np.interp(self.t, self.t_cmd, cum[:, i, j]) for j in range(cum.shape[2])],
                    axis=1,
                )
                for i in range(taus.size)
            ]
        )
        return np.diff(at, axis=1) / np.diff(self.t)[None, :, None]


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """[(first, last)] index runs of True in mask."""
    edges = np.diff(np.concatenate([[0], mask.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def _coarse_blocks(ch: _Channel, target: BlockTarget) -> list[tuple[float, float]]:
    """Intervals where the command is clearly non-zero and the windowed speed is ~0."""
    h = _WINDOW_S[target] / 2
    ahead = np.array([np.interp(ch.t + h, ch.t, ch.pos[:, j]) for j in range(ch.pos.shape[1])]).T
    behind = np.array([np.interp(ch.t - h, ch.t, ch.pos[:, j]) for j in range(ch.pos.shape[1])]).T
    speed = np.abs(ahead - behind) / (2 * h)
    limits = _STILL[target]
    still = np.all(
        speed < np.array([limits[min(j, len(limits) - 1)] for j in range(speed.shape[1])]), axis=1
    )
    commanded = np.abs(ch.cmd).sum(axis=1) > _CMD_MIN[target]
    cmd_at = commanded[np.clip(np.searchsorted(ch.t_cmd, ch.t, side="right") - 1, 0, None)]
    out = []
    for i, j in _runs(still & cmd_at):
        if ch.t[j] - ch.t[i] >= MIN_BLOCK_S:
            out.append((float(ch.t[i]), float(ch.t[j])))
    return out


def _mask(t_cmd: np.ndarray, blocks: list[tuple[float, float]]) -> np.ndarray:
    m = np.zeros(t_cmd.size, dtype=bool)
    for s, e in blocks:
        m |= (t_cmd >= s - 1e-9) & (t_cmd < e - 1e-9)
    return m


def _fit_tau(
    ch: _Channel, blocks: list[tuple[float, float]], free_gain: np.ndarray, taus: np.ndarray
) -> tuple[float, np.ndarray]:
    """Best lag on the grid and the per-channel gains (1 unless free_gain)."""
    meas = ch.measured_rate()
    pred = ch.predicted_rate(taus, _mask(ch.t_cmd, blocks))
    keep = np.ones(meas.shape[0], dtype=bool)
    for s, e in blocks:  # blockage edges are uncertain; the fit looks elsewhere
        keep &= ~((ch.t[1:] > s - 0.2) & (ch.t[:-1] < e + 0.5))
    meas, pred = meas[keep], pred[:, keep]
    num = np.einsum("tkm,km->tm", pred, meas)
    den = np.einsum("tkm,tkm->tm", pred, pred)
    gains = np.where(free_gain, num / np.maximum(den, 1e-300), 1.0)
    cost = np.square(meas[None] - gains[:, None, :] * pred).sum(axis=(1, 2))
    best = int(np.argmin(cost))
    return float(taus[best]), gains[best]


def _refine_tau(
    ch: _Channel, blocks: list[tuple[float, float]], free_gain: np.ndarray
) -> tuple[float, np.ndarray]:
    tau, _ = _fit_tau(ch, blocks, free_gain, _TAU_GRID_S)
    fine = tau * np.geomspace(0.89, 1.12, 25)
    return _fit_tau(ch, blocks, free_gain, fine)


def _refine_blocks(
    ch: _Channel, blocks: list[tuple[float, float]], tau: float, gains: np.ndarray
) -> list[tuple[float, float]]:
    """Each blockage's start and end, chosen among command times to fit the lag model.

    The model is run on a window from 5 lags before the blockage (so the actuator state
    there has settled) to 1.5 s after it; candidates every third command, then each
    command around the best.
    """
    out = list(blocks)
    for i in range(len(blocks)):
        lo, hi = out[i][0] - _REFINE_S - 5 * tau, out[i][1] + _REFINE_S + 1.5
        kc = (ch.t_cmd >= lo) & (ch.t_cmd <= hi)
        km = (ch.t >= lo) & (ch.t <= hi)
        local = _Channel(ch.t_cmd[kc], ch.cmd[kc], ch.t[km], ch.pos[km])
        meas = local.measured_rate()
        for edge in (0, 1):

            def cost(
                c: float,
                edge: int = edge,
                i: int = i,
                local: _Channel = local,
                meas: np.ndarray = meas,
            ) -> float:
                trial = (c, out[i][1]) if edge == 0 else (out[i][0], c)
                if trial[1] - trial[0] <= 0:
                    return np.inf
                pred = local.predicted_rate(np.array([tau]), _mask(local.t_cmd, [trial]))[0]
                return float(np.square(meas - pred * gains).sum())

            cands = local.t_cmd[np.abs(local.t_cmd - out[i][edge]) <= _REFINE_S]
            if not cands.size:
                continue
            coarse = cands[::3]
            best = int(np.argmin([cost(c) for c in coarse])) * 3
            fine = cands[max(0, best - 3) : best + 4]
            pick = float(fine[int(np.argmin([cost(c) for c in fine]))])
            out[i] = (pick, out[i][1]) if edge == 0 else (out[i][0], pick)
    return out


def _base_channel(b: BaseSamples) -> _Channel:
    u = np.array([saturate(row, b.wheel_limit_rad_s) for row in b.wheel_cmd])
    r, W = b.wheel_radius_m, b.track_width_m
    cmd = np.column_stack([r * (u[:, 0] + u[:, 1]) / 2, r * (u[:, 1] - u[:, 0]) / W])
    x, y, th = b.pose.T
    mid = (th[1:] + th[:-1]) / 2
    dd = np.diff(x) * np.cos(mid) + np.diff(y) * np.sin(mid)
    d = np.concatenate([[0.0], np.cumsum(dd)])
    return _Channel(b.t_cmd_s, cmd, b.t_s, np.column_stack([d, th]))


def _arm_channel(a: ArmSamples) -> _Channel:
    u = np.array([saturate(row, a.qd_max) for row in a.qd_cmd])
    return _Channel(a.t_s, u, a.t_s, a.q)


_TARGETS: Mapping[BlockTarget, tuple[str, ...]] = MappingProxyType(
    {BlockTarget.BASE: ("tau_base_s", "turning_efficiency"), BlockTarget.ARM: ("tau_arm_s",)}
)


def identify_plant(base: BaseSamples | None, arm: ArmSamples | None) -> IdentifiedPlant:
    """Fit tau_b and the turning efficiency from the base, tau_a from the arm; find blockages.

    Blockages are found first (commanded but not moving for > MIN_BLOCK_S), left out of
    the fits, then their edges are refined against the fitted lag model.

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
        coarse = _coarse_blocks(ch, target)
        tau, gains = _refine_tau(ch, coarse, free_gain)
        found = _refine_blocks(ch, coarse, tau, gains) if coarse else []
        found = [(a, b) for a, b in found if b - a >= MIN_BLOCK_S]
        if found:
            tau, gains = _refine_tau(ch, found, free_gain)
        names = _TARGETS[target]
        fits[names[0]] = _fitted(names[0], tau)
        if target is BlockTarget.BASE:
            fits[names[1]] = _fitted(names[1], float(gains[1]))
        blocks += [BlockEvent(target, max(0.0, s), e) for s, e in found if e > max(0.0, s)]
    return IdentifiedPlant(
        fits.get("tau_base_s"),
        fits.get("turning_efficiency"),
        fits.get("tau_arm_s"),
        tuple(blocks),
        tuple(notes),
    )

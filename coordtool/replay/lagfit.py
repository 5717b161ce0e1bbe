"""The lag model of a plant channel: held velocity commands through a first-order lag."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from coordtool.core.commands import BlockTarget

__all__ = [
    "MIN_BLOCK_S",
    "TAU_GRID_S",
    "Channel",
    "Profile",
    "coarse_blocks",
    "fit_tau",
    "mask",
    "predicted_travel",
    "profile",
    "refine_blocks",
    "refine_tau",
    "tau_interval",
]

TAU_GRID_S = np.geomspace(0.004, 4.0, 61)
MIN_BLOCK_S = 0.3  # commanded but still for longer than this is a blockage candidate
_REFINE_S = 0.6  # how far a blockage edge is searched around its coarse estimate
_CMD_MIN = {BlockTarget.BASE: 0.01, BlockTarget.ARM: 0.02}  # |v| + |omega|, sum |qd|
_STILL = {BlockTarget.BASE: (0.006, 0.015), BlockTarget.ARM: (0.004,)}  # m/s, rad/s; last repeats
_WINDOW_S = {BlockTarget.BASE: 0.2, BlockTarget.ARM: 0.1}  # speed is averaged over this


@dataclass(frozen=True, slots=True)
class Channel:
    """Held velocity commands (K, m) at t_cmd (K,) and measured positions (M, m) at t (M,)."""

    t_cmd: np.ndarray
    cmd: np.ndarray
    t: np.ndarray
    pos: np.ndarray

    def every(self, period_s: float) -> Channel:
        """The channel with measurements about period_s apart (commands unchanged).

        Rates over consecutive short intervals share their end samples, so their noise is
        correlated; over intervals longer than the noise's scale the residuals are close
        to independent, which the confidence computations assume.
        """
        dt = float(np.median(np.diff(self.t))) if self.t.size > 1 else period_s
        k = max(1, round(period_s / dt))
        return Channel(self.t_cmd, self.cmd, self.t[::k], self.pos[::k])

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


def _runs(flags: np.ndarray) -> list[tuple[int, int]]:
    """[(first, last)] index runs of True in flags."""
    edges = np.diff(np.concatenate([[0], flags.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1, strict=True))


def coarse_blocks(ch: Channel, target: BlockTarget) -> list[tuple[float, float]]:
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


def mask(t_cmd: np.ndarray, blocks: list[tuple[float, float]]) -> np.ndarray:
    m = np.zeros(t_cmd.size, dtype=bool)
    for s, e in blocks:
        m |= (t_cmd >= s - 1e-9) & (t_cmd < e - 1e-9)
    return m


@dataclass(frozen=True, slots=True)
class Profile:
    """The least-squares cost of the lag model over a grid of lags.

    Attributes:
        taus: (T,) lags [s].
        cost: (T,) sum of squared rate residuals, every channel.
        gains: (T, m) the best gain of each channel at each lag (1 where not free).
        resid_var: (T, m) residual variance of each channel [(unit/s)^2].
        signal: (T, m) sum of squared predicted rates (the excitation) of each channel.
        n: residuals per channel.
    """

    taus: np.ndarray
    cost: np.ndarray
    gains: np.ndarray
    resid_var: np.ndarray
    signal: np.ndarray
    n: int


def profile(
    ch: Channel, blocks: list[tuple[float, float]], free_gain: np.ndarray, taus: np.ndarray
) -> Profile:
    """The cost of each lag in taus, blockages (and their uncertain edges) left out."""
    meas = ch.measured_rate()
    pred = ch.predicted_rate(taus, mask(ch.t_cmd, blocks))
    keep = np.ones(meas.shape[0], dtype=bool)
    for s, e in blocks:  # blockage edges are uncertain; the fit looks elsewhere
        keep &= ~((ch.t[1:] > s - 0.2) & (ch.t[:-1] < e + 0.5))
    meas, pred = meas[keep], pred[:, keep]
    num = np.einsum("tkm,km->tm", pred, meas)
    den = np.einsum("tkm,tkm->tm", pred, pred)
    gains = np.where(free_gain, num / np.maximum(den, 1e-300), 1.0)
    resid = np.square(meas[None] - gains[:, None, :] * pred).sum(axis=1)
    n = int(meas.shape[0])
    dof = max(n - 1, 1)
    return Profile(taus, resid.sum(axis=1), gains, resid / dof, den, n)


def fit_tau(
    ch: Channel, blocks: list[tuple[float, float]], free_gain: np.ndarray, taus: np.ndarray
) -> tuple[float, np.ndarray]:
    """Best lag on the grid and the per-channel gains (1 unless free_gain)."""
    prof = profile(ch, blocks, free_gain, taus)
    best = int(np.argmin(prof.cost))
    return float(taus[best]), prof.gains[best]


def tau_interval(
    ch: Channel, blocks: list[tuple[float, float]], free_gain: np.ndarray, tau: float
) -> tuple[float, float] | None:
    """Approximate 95 % interval of the lag: where the cost is within chi2(1) of its minimum.

    The residual variance is the minimum cost per residual (rates over consecutive
    intervals are correlated, so the interval is a lower bound on the uncertainty).
    None when the cost stays that flat from tau / 3 to 3 tau: the log cannot tell.
    """
    prof = profile(ch, blocks, free_gain, tau * np.geomspace(1 / 3, 3, 49))
    c_min = float(prof.cost.min())
    var = c_min / max(prof.n * ch.cmd.shape[1] - 1, 1)
    near = prof.cost <= c_min + 3.84 * var
    if near[0] or near[-1]:
        return None
    idx = np.flatnonzero(near)  # one grid step beyond the last point within: a bound
    return float(prof.taus[idx[0] - 1]), float(prof.taus[idx[-1] + 1])


def predicted_travel(ch: Channel, tau: float, gains: np.ndarray, a: float, b: float) -> np.ndarray:
    """(m,) what the lag model moves over [a, b] when nothing blocks it."""
    inside = (ch.t[1:] > a) & (ch.t[:-1] < b)
    rate = ch.predicted_rate(np.array([tau]), np.zeros(ch.t_cmd.size, dtype=bool))[0] * gains
    return (rate[inside] * np.diff(ch.t)[inside, None]).sum(axis=0)


def refine_tau(
    ch: Channel, blocks: list[tuple[float, float]], free_gain: np.ndarray
) -> tuple[float, np.ndarray]:
    tau, _ = fit_tau(ch, blocks, free_gain, TAU_GRID_S)
    fine = tau * np.geomspace(0.89, 1.12, 25)
    return fit_tau(ch, blocks, free_gain, fine)


def refine_blocks(
    ch: Channel, blocks: list[tuple[float, float]], tau: float, gains: np.ndarray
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
        local = Channel(ch.t_cmd[kc], ch.cmd[kc], ch.t[km], ch.pos[km])
        meas = local.measured_rate()
        for edge in (0, 1):

            def cost(
                c: float,
                edge: int = edge,
                i: int = i,
                local: Channel = local,
                meas: np.ndarray = meas,
            ) -> float:
                trial = (c, out[i][1]) if edge == 0 else (out[i][0], c)
                if trial[1] - trial[0] <= 0:
                    return np.inf
                pred = local.predicted_rate(np.array([tau]), mask(local.t_cmd, [trial]))[0]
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

"""The controllers' names in one place: the defaults, the baseline, titles and colours."""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from types import MappingProxyType

__all__ = [
    "BASELINE",
    "COMPENSATED",
    "DEFAULT_CONTROLLERS",
    "PALETTE",
    "PERCEPTIVE",
    "RECORDED",
    "TRADITIONAL",
    "colours",
    "compared",
    "title_of",
]

TRADITIONAL = "traditional"
PERCEPTIVE = "perceptive"
COMPENSATED = "compensated"
"""The third built-in (not in the paper; docs/theory.md C1-C8)."""
RECORDED = "recorded"
"""The entry of a replayed log's own run (what the robot did), beside the controllers."""

DEFAULT_CONTROLLERS: tuple[str, ...] = (TRADITIONAL, PERCEPTIVE)
"""What simulate, replay and a sweep run when no controllers are named: the paper's two."""

BASELINE = TRADITIONAL
"""The controller every ratio and headline is taken against."""

_TITLES: Mapping[str, str] = MappingProxyType(
    {
        TRADITIONAL: "Traditional (time-based)",
        PERCEPTIVE: "Perceptive reference",
        COMPENSATED: "Compensated (perceptive + arm compensation)",
        RECORDED: "Recorded (from the log)",
    }
)
_COLOURS: Mapping[str, str] = MappingProxyType(
    {TRADITIONAL: "#d62728", PERCEPTIVE: "#1f77b4", COMPENSATED: "#ff7f0e", RECORDED: "#2ca02c"}
)
PALETTE = ("#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f")
"""Colours of the other controllers, taken in turn (cycled when there are more)."""


def title_of(name: str) -> str:
    """The display title of a controller: the known ones' own, else one made of the name.

    ``my_damped_arm`` becomes ``My damped arm``.
    """
    if name in _TITLES:
        return _TITLES[name]
    text = " ".join(name.replace("_", " ").split())
    return text[:1].upper() + text[1:] if text else name


def colours(names: Iterable[str]) -> Mapping[str, str]:
    """A colour for each name: the known controllers' fixed ones, the others PALETTE in turn.

    Args:
        names: the controllers drawn together (e.g. a run's), in display order.
    """
    out: dict[str, str] = {}
    others = 0
    for name in dict.fromkeys(names):
        if name in _COLOURS:
            out[name] = _COLOURS[name]
        else:
            out[name] = PALETTE[others % len(PALETTE)]
            others += 1
    return MappingProxyType(out)


def compared(names: Sequence[str]) -> tuple[str, ...]:
    """The controllers compared against BASELINE among ``names``: every other but RECORDED.

    Empty when BASELINE is not among them (nothing to compare against).
    """
    if BASELINE not in names:
        return ()
    return tuple(n for n in dict.fromkeys(names) if n not in (BASELINE, RECORDED))

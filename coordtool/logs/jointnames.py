"""Joint names of another robot: a log name -> URDF name map, and a suggested one."""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence

from coordtool.errors import BadConfigError

__all__ = ["describe_map", "parse_joint_map", "suggest_joint_map"]

_TOKEN = re.compile(r"[A-Za-z]+|\d+")


def parse_joint_map(items: Iterable[str], flag: str = "--joint-map") -> tuple[tuple[str, str], ...]:
    """(log name, URDF name) pairs of repeated ``LOG=URDF`` items.

    Raises:
        BadConfigError: an item without ``=`` or with an empty side, or a log name given
            twice, naming the item.
    """
    out: dict[str, str] = {}
    for item in items:
        log, sep, urdf = item.partition("=")
        log, urdf = log.strip(), urdf.strip()
        if not sep or not log or not urdf:
            raise BadConfigError(f"{flag} {item!r}: expected LOG_NAME=URDF_NAME")
        if log in out and out[log] != urdf:
            raise BadConfigError(f"{flag} {item!r}: {log} is already mapped to {out[log]}")
        out[log] = urdf
    return tuple(out.items())


def _tokens(name: str, shift: int = 0) -> tuple[str, ...]:
    """Sorted word and number tokens, numbers shifted (so arm_1_joint ~ arm_joint_1)."""
    toks = [str(int(t) + shift) if t.isdigit() else t.lower() for t in _TOKEN.findall(name)]
    return tuple(sorted(toks))


def _by_affix(wanted: Sequence[str], seen: Sequence[str]) -> dict[str, str] | None:
    """The map when every seen name is prefix + wanted + suffix with one prefix and suffix."""
    for w in wanted:
        for s in seen:
            i = s.find(w)
            if i < 0 or s == w:
                continue
            pre, post = s[:i], s[i + len(w) :]
            cand = {pre + x + post: x for x in wanted}
            if all(c in seen for c in cand):
                return cand
    return None


def _by_tokens(wanted: Sequence[str], seen: Sequence[str]) -> dict[str, str] | None:
    """The map when each wanted name has exactly one seen name with its tokens (one shift)."""
    for shift in (0, -1, 1):
        index: dict[tuple[str, ...], list[str]] = {}
        for s in seen:
            index.setdefault(_tokens(s), []).append(s)
        cand = {}
        for w in wanted:
            hits = index.get(_tokens(w, shift), [])
            if len(hits) != 1:
                break
            cand[hits[0]] = w
        else:
            return cand
    return None


def suggest_joint_map(wanted: Sequence[str], seen: Sequence[str]) -> dict[str, str] | None:
    """A {log name: URDF name} map when the seen names differ from the wanted by a pattern.

    Patterns: one prefix and/or suffix (``robot1/arm_joint_1``), the same words in
    another order (``wheel_left_joint``), numbering from 0 instead of 1 (or the reverse).
    None when no pattern maps every wanted name to a distinct seen name.

    Args:
        wanted: the robot's joint names that the log lacks.
        seen: the names the log has (a JointState message's names).
    """
    missing = [w for w in wanted if w not in seen]
    if not missing:
        return None
    others = [s for s in seen if s not in wanted]
    for rule in (_by_affix, _by_tokens):
        found = rule(missing, others)
        if found is not None and len(set(found.values())) == len(missing):
            return found
    return None


def describe_map(mapping: Mapping[str, str]) -> str:
    """The map as flags: ``--joint-map a=b --joint-map c=d``."""
    return " ".join(f"--joint-map {k}={v}" for k, v in mapping.items())

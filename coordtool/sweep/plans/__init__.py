"""The sweep plans shipped with coordtool, usable by name: ``coordtool sweep example``."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType

from coordtool.errors import BadConfigError

__all__ = ["BUILTIN_PLANS", "plan_file"]

BUILTIN_PLANS: Mapping[str, Path] = MappingProxyType(
    {path.stem: path for path in sorted(Path(__file__).parent.glob("*.toml"))}
)
"""Name -> SWEEP.toml of every shipped plan."""


def plan_file(text: str | Path) -> Path:
    """The SWEEP.toml a command-line argument names: a file, else a shipped plan's name.

    Raises:
        BadConfigError: neither a file nor a shipped plan.
    """
    path = Path(text)
    if path.is_file():
        return path
    if str(text) in BUILTIN_PLANS:
        return BUILTIN_PLANS[str(text)]
    raise BadConfigError(
        f"{text}: no such file; expected a SWEEP.toml or a shipped plan "
        f"({', '.join(BUILTIN_PLANS)})"
    )

"""TOML at the edge: read a file, build settings dataclasses from tables, one number rule."""

from __future__ import annotations

import math
import stat
import tomllib
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, fields
from pathlib import Path
from typing import Any, TypeVar

from coordtool.core.run_limits import MAX_POSITION
from coordtool.errors import BadConfigError

__all__ = [
    "InitialTable",
    "initial_table",
    "integer",
    "number",
    "number_list",
    "read_toml",
    "settings_from_table",
    "table_number",
]


def read_toml(path: Path) -> dict[str, Any]:
    """Read a TOML file, turning every failure into a BadConfigError naming the file.

    Only a regular file is opened: a FIFO or a device would block or never end.
    """
    try:
        mode = path.stat().st_mode
        if not stat.S_ISREG(mode) and not stat.S_ISDIR(mode):
            raise BadConfigError(f"{path}: not a regular file; expected a TOML file")
        with path.open("rb") as handle:
            return tomllib.load(handle)
    except FileNotFoundError as err:
        raise BadConfigError(f"{path}: no such file") from err
    except IsADirectoryError as err:
        raise BadConfigError(f"{path}: is a directory, expected a TOML file") from err
    except OSError as err:
        raise BadConfigError(f"{path}: cannot be read ({err.strerror or err})") from err
    except tomllib.TOMLDecodeError as err:
        raise BadConfigError(f"{path}: not valid TOML ({err})") from err
    except UnicodeDecodeError as err:
        raise BadConfigError(f"{path}: not a text file") from err


T = TypeVar("T")


def settings_from_table(cls: type[T], table: Mapping[str, Any], where: str) -> T:
    """Build a frozen settings dataclass from a TOML table, rejecting unknown keys.

    Args:
        cls: the dataclass type.
        table: the TOML table.
        where: how to name the table in errors, e.g. ``"scenario.toml [plant]"``.
    """
    if not isinstance(table, Mapping):
        raise BadConfigError(f"{where}: expected a table")
    known = {f.name: f for f in fields(cls)}  # type: ignore[arg-type]
    kwargs: dict[str, Any] = {}
    for key, value in table.items():
        if key not in known:
            raise BadConfigError(
                f"{where}: unknown key {key!r}; expected one of {', '.join(sorted(known))}"
            )
        default = known[key].default
        kwargs[key] = _coerce(value, None if default is MISSING else default, f"{where} {key}")
    try:
        return cls(**kwargs)
    except TypeError as err:
        raise BadConfigError(f"{where}: {err}") from err


def number(value: Any, where: str) -> float:
    """The one number rule of every TOML file: a finite integer or float (not a boolean).

    Args:
        value: the TOML value.
        where: how to name it in errors, e.g. ``"scenario.toml rate_hz"``.

    Raises:
        BadConfigError: ``<where> = <value>: expected a number``.
    """
    if not _is_number(value):
        raise BadConfigError(f"{where} = {value!r}: expected a number")
    return float(value)


def _is_number(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, int | float) and math.isfinite(value)


def table_number(table: Mapping[str, Any], key: str, default: float, where: str) -> float:
    """``table[key]`` (``default`` when absent) by the number rule, named ``<where> <key>``."""
    return number(table.get(key, default), f"{where} {key}")


def integer(value: Any, where: str) -> int:
    """A non-negative TOML integer (a seed, a count); a float of integral value is refused.

    Raises:
        BadConfigError: ``<where> = <value>: expected a non-negative integer``.
    """
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise BadConfigError(f"{where} = {value!r}: expected a non-negative integer")
    return value


@dataclass(frozen=True, slots=True)
class InitialTable:
    """The ``[initial]`` table of a scenario or record TOML.

    Attributes:
        base: (x_b [m], y_b [m], theta_b [rad]) start pose.
        q: start joints [rad]; None = the robot's home posture.
    """

    base: tuple[float, float, float] = (0.0, 0.0, 0.0)
    q: tuple[float, ...] | None = None


def initial_table(data: Mapping[str, Any], where: str) -> InitialTable:
    """Read the ``[initial]`` table (keys ``base``, ``q``, both optional) of a TOML file.

    Raises:
        BadConfigError: naming ``where [initial]`` and the key at fault.
    """
    initial = data.get("initial", {})
    if not isinstance(initial, Mapping) or set(initial) - {"base", "q"}:
        raise BadConfigError(f"{where} [initial]: expected keys 'base' and/or 'q'")
    at = f"{where} [initial] base"
    base = _bounded(number_list(initial.get("base", [0.0, 0.0, 0.0]), 3, at), at)
    q = initial.get("q")
    if q is not None:
        q = _bounded(number_list(q, None, f"{where} [initial] q"), f"{where} [initial] q")
    return InitialTable((base[0], base[1], base[2]), q)


def _bounded(values: tuple[float, ...], where: str) -> tuple[float, ...]:
    """The values, each at most MAX_POSITION in magnitude (metres or radians)."""
    for v in values:
        if abs(v) > MAX_POSITION:
            raise BadConfigError(
                f"{where} = {list(values)}: {v:g} is beyond {MAX_POSITION:g}; expected a "
                "position [m] or angle [rad] of a robot"
            )
    return values


def _coerce(value: Any, default: Any, where: str) -> Any:
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise BadConfigError(f"{where} = {value!r}: expected true or false")
        return value
    if isinstance(default, int) and not isinstance(default, bool):
        if not isinstance(value, int) or isinstance(value, bool):
            raise BadConfigError(f"{where} = {value!r}: expected an integer")
        return value
    if isinstance(default, float) or default is None:
        if default is None and isinstance(value, list | str):
            return tuple(value) if isinstance(value, list) else value
        return number(value, where)
    if isinstance(default, tuple):
        if not isinstance(value, list) or len(value) != len(default):
            raise BadConfigError(f"{where} = {value!r}: expected a list of {len(default)} values")
        return tuple(_coerce(v, d, where) for v, d in zip(value, default, strict=True))
    if isinstance(default, str):
        if not isinstance(value, str):
            raise BadConfigError(f"{where} = {value!r}: expected a string")
        return value
    return value


def number_list(value: Any, n: int | None, where: str) -> tuple[float, ...]:
    """A TOML list of n finite numbers (any length when n is None), as floats.

    Raises:
        BadConfigError: naming ``where`` and the value.
    """
    if (
        not isinstance(value, list)
        or (n is not None and len(value) != n)
        or not all(_is_number(v) for v in value)
    ):
        size = f"{n} " if n is not None else ""
        raise BadConfigError(f"{where} = {value!r}: expected a list of {size}numbers")
    return tuple(float(v) for v in value)

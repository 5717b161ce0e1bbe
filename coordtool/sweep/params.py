"""The parameters a sweep can vary: name -> where it lives and how to apply and read it."""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, replace
from enum import StrEnum
from types import MappingProxyType
from typing import Literal, TypeVar

from coordtool.core.commands import BlockEvent, BlockTarget
from coordtool.core.settings import ControllerSettings, PlantSettings
from coordtool.errors import BadConfigError

__all__ = [
    "PARAMS",
    "Param",
    "ParamTarget",
    "RunSettings",
    "apply_value",
    "apply_values",
    "read_value",
]


class ParamTarget(StrEnum):
    """Which part of a run a parameter changes."""

    PLANT = "plant"
    CONTROLLER = "controller"
    INPUTS = "inputs"
    BLOCK = "block"


@dataclass(frozen=True, slots=True)
class Param:
    """One sweepable parameter.

    Attributes:
        name: the SWEEP.toml key and the sweep.parquet column.
        target: which settings it changes.
        field: the attribute of that settings object.
        dtype: ``"float"`` or ``"int"`` (seeds).
        doc: one line for docs and error messages.
        low: smallest allowed value, checked here (settings classes check their own).
        low_open: the value must be strictly greater than ``low``.
    """

    name: str
    target: ParamTarget
    field: str
    dtype: Literal["float", "int"]
    doc: str
    low: float | None = None
    low_open: bool = False


@dataclass(frozen=True, slots=True)
class RunSettings:
    """Everything a sweep changes in one run, before the inputs are built.

    Attributes:
        plant: plant settings (validated ranges, see PlantSettings).
        controller: controller gains.
        seed: operator and plant-noise seed; None keeps the scenario's.
        duration_s: session length; None keeps the scenario's.
        rate_hz: control rate; None keeps the scenario's.
        block_target: the subsystem the swept obstacle stops.
        block_start_s: start of the swept obstacle; None keeps the scenario's.
        block_length_s: its length (0 = no obstacle); None keeps the scenario's.
    """

    plant: PlantSettings
    controller: ControllerSettings
    seed: int | None = None
    duration_s: float | None = None
    rate_hz: float | None = None
    block_target: BlockTarget = BlockTarget.BASE
    block_start_s: float | None = None
    block_length_s: float | None = None

    def events(self, default: tuple[BlockEvent, ...]) -> tuple[BlockEvent, ...]:
        """The run's obstacles: the defaults, with the swept obstacle replacing its target's.

        Raises:
            BadConfigError: only one of start and length is swept and the defaults have no
                obstacle of the target to take the other from.
        """
        if self.block_start_s is None and self.block_length_s is None:
            return default
        own = [e for e in default if e.target is self.block_target]
        others = tuple(e for e in default if e.target is not self.block_target)
        base_start = own[0].start_s if own else None
        base_length = own[0].end_s - own[0].start_s if own else None
        start = self.block_start_s if self.block_start_s is not None else base_start
        length = self.block_length_s if self.block_length_s is not None else base_length
        if start is None or length is None:
            missing = "block_start_s" if start is None else "block_length_s"
            raise BadConfigError(
                f"{missing}: the scenario has no {self.block_target.value} obstacle to take it "
                "from; give both block_start_s and block_length_s"
            )
        if length == 0:
            return others
        return (*others, BlockEvent(self.block_target, start, start + length))


def _set_plant(s: RunSettings, field: str, value: float) -> RunSettings:
    return replace(s, plant=replace(s.plant, **{field: value}))  # type: ignore[arg-type]


def _set_controller(s: RunSettings, field: str, value: float) -> RunSettings:
    return replace(s, controller=replace(s.controller, **{field: value}))  # type: ignore[arg-type]


def _set_self(s: RunSettings, field: str, value: float) -> RunSettings:
    return replace(s, **{field: value})  # type: ignore[arg-type]


def _get_plant(s: RunSettings, field: str) -> float | None:
    return float(getattr(s.plant, field))


def _get_controller(s: RunSettings, field: str) -> float | None:
    return float(getattr(s.controller, field))


def _get_self(s: RunSettings, field: str) -> float | None:
    value = getattr(s, field)
    return None if value is None else float(value)


_APPLY: Mapping[ParamTarget, Callable[[RunSettings, str, float], RunSettings]] = MappingProxyType(
    {
        ParamTarget.PLANT: _set_plant,
        ParamTarget.CONTROLLER: _set_controller,
        ParamTarget.INPUTS: _set_self,
        ParamTarget.BLOCK: _set_self,
    }
)
_READ: Mapping[ParamTarget, Callable[[RunSettings, str], float | None]] = MappingProxyType(
    {
        ParamTarget.PLANT: _get_plant,
        ParamTarget.CONTROLLER: _get_controller,
        ParamTarget.INPUTS: _get_self,
        ParamTarget.BLOCK: _get_self,
    }
)

_P, _C, _I, _B = ParamTarget.PLANT, ParamTarget.CONTROLLER, ParamTarget.INPUTS, ParamTarget.BLOCK
PARAMS: Mapping[str, Param] = MappingProxyType(
    {
        p.name: p
        for p in (
            Param("tau_b_s", _P, "tau_base_s", "float", "base wheel-speed lag [s] (0.3-1.0)"),
            Param("turning_efficiency", _P, "turning_efficiency", "float",
                  "realised / commanded turning rate (0.7-1.0)"),
            Param("tau_a_s", _P, "tau_arm_s", "float", "arm joint-velocity lag [s] (0.01-0.05)"),
            Param("slip_v_std", _P, "slip_v_std", "float", "relative forward-speed slip (std)"),
            Param("slip_omega_std", _P, "slip_omega_std", "float", "relative turn slip (std)"),
            Param("k_r", _C, "k_r", "float", "traditional task-space gain K_r [1/s]"),
            Param("k_b", _C, "k_b", "float", "perceptive base gain k_b [1/s]"),
            Param("k_a", _C, "k_a", "float", "perceptive arm gain k_a [1/s]"),
            Param("k_null", _C, "k_null", "float", "null-space manipulability gain"),
            Param("k_posture", _C, "k_posture", "float",
                  "perceptive arm's null-space pull to the plan's joints [1/s]"),
            Param("damping", _C, "damping", "float", "pseudo-inverse damping"),
            Param("rho_m", _C, "rho_m", "float", "rotation length of the arc length [m]"),
            Param("k_limit", _C, "k_limit", "float",
                  "null-space push out of the joint-limit zones [1/s]"),
            Param("w_wheels", _C, "w_wheels", "float",
                  "weight of wheel motion in the weighted pseudo-inverse"),
            Param("w_joints", _C, "w_joints", "float",
                  "weight of joint motion in the weighted pseudo-inverse"),
            Param("seed", _I, "seed", "int", "operator and plant-noise seed", 0.0),
            Param("duration_s", _I, "duration_s", "float", "session length [s]", 0.0, True),
            Param("rate_hz", _I, "rate_hz", "float", "control rate [Hz]", 0.0, True),
            Param("block_start_s", _B, "block_start_s", "float", "obstacle start [s]", 0.0),
            Param("block_length_s", _B, "block_length_s", "float",
                  "obstacle length [s] (0 = none)", 0.0),
        )
    }
)  # fmt: skip


def _typed(name: str, value: float) -> float:
    """The value as its parameter's type, checked against the parameter's own lower bound."""
    param = PARAMS[name]
    typed: float = int(value) if param.dtype == "int" else float(value)
    if param.low is not None and (typed <= param.low if param.low_open else typed < param.low):
        relation = ">" if param.low_open else ">="
        raise BadConfigError(f"{name} = {typed:g}: expected a value {relation} {param.low:g}")
    return typed


def apply_value(settings: RunSettings, name: str, value: float) -> RunSettings:
    """Settings with one parameter set (validated by the settings classes).

    Raises:
        KeyError: unknown parameter name.
        BadConfigError: the value is outside the parameter's allowed range.
    """
    param = PARAMS[name]
    return _APPLY[param.target](settings, param.field, _typed(name, value))


_Settings = TypeVar("_Settings", PlantSettings, ControllerSettings)


@functools.lru_cache(maxsize=4096)
def _with_fields(obj: _Settings, values: tuple[tuple[str, float], ...]) -> _Settings:
    """A frozen settings object with some fields changed (validated); runs share the copies."""
    return replace(obj, **dict(values))  # type: ignore[arg-type]


def apply_values(settings: RunSettings, values: Iterable[tuple[str, float]]) -> RunSettings:
    """Settings with several parameters set at once: one validated copy per settings object.

    The same settings as ``apply_value`` of each in turn (a parameter given twice keeps its
    last value), at a fraction of the cost: a sweep resolves every run this way.

    Raises:
        KeyError: unknown parameter name.
        BadConfigError: a value is outside its parameter's allowed range.
    """
    by_target: dict[ParamTarget, dict[str, float]] = {}
    for name, value in values:
        param = PARAMS[name]
        by_target.setdefault(param.target, {})[param.field] = _typed(name, value)
    plant, controller = settings.plant, settings.controller
    if ParamTarget.PLANT in by_target:
        plant = _with_fields(plant, tuple(by_target[ParamTarget.PLANT].items()))
    if ParamTarget.CONTROLLER in by_target:
        controller = _with_fields(controller, tuple(by_target[ParamTarget.CONTROLLER].items()))
    own = {**by_target.get(ParamTarget.INPUTS, {}), **by_target.get(ParamTarget.BLOCK, {})}
    return replace(settings, plant=plant, controller=controller, **own)  # type: ignore[arg-type]


def read_value(settings: RunSettings, name: str) -> float:
    """The value a parameter has in these settings (NaN where the scenario decides)."""
    param = PARAMS[name]
    value = _READ[param.target](settings, param.field)
    return math.nan if value is None else value

"""Expand a SweepPlan into its runs: sources x grid product x seeded random draws."""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import zlib
from collections.abc import Callable, Mapping
from types import MappingProxyType

import numpy as np

from coordtool.errors import BadConfigError
from coordtool.sweep.params import PARAMS
from coordtool.sweep.spec import (
    Choice,
    LogUniform,
    RandomAxis,
    RunSpec,
    Setting,
    SourceRef,
    SweepPlan,
    Uniform,
)

__all__ = ["MAX_RUNS", "draw_values", "expand", "plan_size", "run_id"]

MAX_RUNS = 100_000
"""The most runs one SWEEP.toml may expand into: the specs and the client's bookkeeping
stay a few hundred MB; a larger study is several sweeps (or a resume of edited plans)."""

_Law = Uniform | LogUniform | Choice


def _uniform(rng: np.random.Generator, law: _Law, n: int, integer: bool) -> list[float | int]:
    assert isinstance(law, Uniform)
    if integer:
        return [int(v) for v in rng.integers(math.ceil(law.low), math.floor(law.high),
                                             size=n, endpoint=True)]  # fmt: skip
    return [float(v) for v in rng.uniform(law.low, law.high, size=n)]


def _log_uniform(rng: np.random.Generator, law: _Law, n: int, integer: bool) -> list[float | int]:
    assert isinstance(law, LogUniform)
    return [float(v) for v in np.exp(rng.uniform(math.log(law.low), math.log(law.high), n))]


def _choice(rng: np.random.Generator, law: _Law, n: int, integer: bool) -> list[float | int]:
    assert isinstance(law, Choice)
    return [law.values[int(i)] for i in rng.integers(0, len(law.values), size=n)]


_DRAW: Mapping[type, Callable[[np.random.Generator, _Law, int, bool], list[float | int]]] = (
    MappingProxyType({Uniform: _uniform, LogUniform: _log_uniform, Choice: _choice})
)


def draw_values(axis: RandomAxis, draws: int, draw_seed: int) -> tuple[float | int, ...]:
    """The values of one random axis: its own stream, so adding an axis changes no other.

    Args:
        axis: the parameter and its law.
        draws: how many values.
        draw_seed: the plan's seed of the random draws.
    """
    rng = np.random.default_rng([draw_seed, zlib.crc32(axis.name.encode())])
    integer = PARAMS[axis.name].dtype == "int"
    return tuple(_DRAW[type(axis.law)](rng, axis.law, draws, integer))


def _json_number(value: float | int) -> str:
    """``json.dumps`` of a parameter value, without the encoder's overhead for plain numbers."""
    if type(value) is int or (type(value) is float and math.isfinite(value)):
        return repr(value)
    return json.dumps(value)


_NAME_JSON = {name: json.dumps(name) for name in PARAMS}


def _id_text(head: str, settings: tuple[Setting, ...], tail: str) -> str:
    pairs = ",".join(f"[{_NAME_JSON[s.name]},{_json_number(s.value)}]" for s in settings)
    return f"{head}{pairs}{tail}"


def _id_ends(source: SourceRef, robot: str | None, block_target: str) -> tuple[str, str]:
    """The JSON text of a run's id document around its settings (sorted keys, no spaces)."""
    head = f'{{"block_target":{json.dumps(block_target)},"robot":{json.dumps(robot)},"settings":['
    tail = f'],"source":[{json.dumps(source.kind.value)},{json.dumps(source.location)}]}}'
    return head, tail


def run_id(source: SourceRef, robot: str | None, block_target: str,
           settings: tuple[Setting, ...]) -> str:  # fmt: skip
    """A stable 16-hex-digit id of a run's content (not of its position in the sweep).

    The SHA-256 of ``json.dumps({"source": [kind, location], "robot": robot,
    "block_target": block_target, "settings": [[name, value], ...]}, sort_keys=True,
    separators=(",", ":"))``, written out directly (the same text, a sweep's ids are made
    by the hundred thousand).
    """
    head, tail = _id_ends(source, robot, block_target)
    return hashlib.sha256(_id_text(head, settings, tail).encode()).hexdigest()[:16]


def plan_size(plan: SweepPlan) -> int:
    """Runs a plan expands into before duplicates are dropped: sources x grid x draws."""
    return len(plan.sources) * math.prod(len(a.values) for a in plan.grid) * max(1, plan.draws)


def expand(
    plan: SweepPlan, max_runs: int = MAX_RUNS, max_runs_label: str = "max_runs"
) -> tuple[RunSpec, ...]:
    """Every run of a plan, in a deterministic order, without duplicates.

    Order: for each source, for each grid point (last axis fastest), for each draw.
    ``max_runs_label`` names the limit in messages (e.g. the command line's --max-runs).

    Raises:
        BadConfigError: the plan has more than ``max_runs`` runs (checked before any is made).
    """
    size = plan_size(plan)
    if size > max_runs:
        axes = " x ".join([f"{len(plan.sources)} sources",
                           *(f"{len(a.values)} {a.name}" for a in plan.grid),
                           *([f"{plan.draws} draws"] if plan.draws else [])])  # fmt: skip
        raise BadConfigError(
            f"{plan.path}: {size} runs ({axes}); expected at most {max_runs}: split the sweep "
            f"into several files, or raise the limit with {max_runs_label}"
        )
    grid_points = list(itertools.product(*(
        [Setting(axis.name, v) for v in axis.values] for axis in plan.grid
    )))  # fmt: skip
    columns = [
        [Setting(axis.name, v) for v in draw_values(axis, plan.draws, plan.draw_seed)]
        for axis in plan.random
    ]
    draw_points: list[tuple[Setting, ...]] = (
        [tuple(col[i] for col in columns) for i in range(plan.draws)] if columns else [()]
    )
    specs: dict[str, RunSpec] = {}
    for source in plan.sources:
        head, tail = _id_ends(source, plan.robot, plan.block_target.value)
        for grid_point in grid_points:
            for draw_point in draw_points:
                settings = tuple(sorted((*plan.fixed, *grid_point, *draw_point),
                                        key=lambda s: s.name))  # fmt: skip
                text = _id_text(head, settings, tail)
                rid = hashlib.sha256(text.encode()).hexdigest()[:16]
                if rid not in specs:
                    specs[rid] = RunSpec(rid, len(specs), source, plan.robot, plan.block_target,
                                         settings, plan.controllers)  # fmt: skip
    return tuple(specs.values())

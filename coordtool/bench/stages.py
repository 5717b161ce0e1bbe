"""Bench: where the CPU of a `coordtool simulate` command goes, stage by stage.

The command runs in a child process (``python -m coordtool.bench.stages --child``) whose
clock charges every moment of its CPU time to one stage: imports (every ``import``
statement, wherever it runs), the inputs (robot, scenario, commands), the closed loop, the
metrics, the time reference r^d(t) of the time_* metrics, timeseries.parquet, log.mcap
(its spill files and its writing) and the rest (argument parsing, console, metrics.json,
the result directory). Nested stages are charged exclusively (the reference's time is not
also the metrics'); with ``startup`` (the interpreter, before the child's first line) and
``exit`` (after the command returned: the interpreter's shutdown, the kernel's count of the
process's CPU less the clock's), they add up to the process's CPU. The wrappers change no
output: the files are those of the command run alone.
"""

from __future__ import annotations

import argparse
import builtins
import functools
import json
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["STAGES", "StageClock", "StageSplit", "simulate_stages", "stage_split", "stages_row"]

STAGES = (
    "startup",
    "imports",
    "inputs",
    "loop",
    "metrics",
    "time_reference",
    "parquet",
    "mcap",
    "other",
    "exit",
)
"""The stages of a simulate command, in the order of the table."""


class StageClock:
    """CPU time (this process, its threads included) charged to the innermost stage open."""

    def __init__(self, root: str = "other") -> None:
        self.seconds: dict[str, float] = {}
        self._stack = [root]
        self._last = time.process_time()

    def _charge(self) -> None:
        now = time.process_time()
        stage = self._stack[-1]
        self.seconds[stage] = self.seconds.get(stage, 0.0) + now - self._last
        self._last = now

    def enter(self, stage: str) -> None:
        self._charge()
        self._stack.append(stage)

    def leave(self) -> None:
        self._charge()
        self._stack.pop()

    def wrap(self, stage: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """fn, its calls charged to stage."""

        @functools.wraps(fn)
        def timed(*args: Any, **kwargs: Any) -> Any:
            self.enter(stage)
            try:
                return fn(*args, **kwargs)
            finally:
                self.leave()

        return timed

    def done(self) -> dict[str, float]:
        """The seconds per stage so far."""
        self._charge()
        return dict(self.seconds)


def _instrument(clock: StageClock) -> None:
    """Charge simulate's stages: wrap the functions it calls where it looks them up."""
    builtins.__import__ = clock.wrap("imports", builtins.__import__)
    from coordtool.app import jobs
    from coordtool.core.metrics import MetricsAccumulator, TimeReferenceStream
    from coordtool.results import stream
    from coordtool.results.spill import TraceSpill
    from coordtool.results.timeseries_writer import TimeseriesWriter

    for name in ("load_robot", "load_scenario", "build_inputs", "resolve_controllers"):
        setattr(jobs, name, clock.wrap("inputs", getattr(jobs, name)))
    stream.stream_controller = clock.wrap("loop", stream.stream_controller)
    stream.write_trace_log = clock.wrap("mcap", stream.write_trace_log)
    for cls, method, stage in (
        (MetricsAccumulator, "add", "metrics"),
        (MetricsAccumulator, "result", "metrics"),
        (TimeReferenceStream, "rows", "time_reference"),
        (TimeseriesWriter, "write", "parquet"),
        (TimeseriesWriter, "close", "parquet"),
        (TraceSpill, "write", "mcap"),
        (TraceSpill, "finish", "mcap"),
    ):
        setattr(cls, method, clock.wrap(stage, getattr(cls, method)))


def _child(out_json: Path, args: list[str]) -> None:
    """Run `coordtool ARGS` here, its stages charged; write them to out_json."""
    startup = time.process_time()
    clock = StageClock()
    clock.enter("imports")
    from coordtool.app.process import command_process

    command_process()  # main() calls it again, too late here: _instrument imports pyarrow
    _instrument(clock)
    from coordtool.app.cli import main

    clock.leave()
    sys.argv = ["coordtool", *args]
    try:
        main()
    except SystemExit as end:
        if end.code:
            raise
    seconds = clock.done()
    seconds["startup"] = startup
    out_json.write_text(json.dumps(seconds))


@dataclass(frozen=True, slots=True)
class StageSplit:
    """The CPU of one simulate command by stage (the least of each over the rounds).

    Attributes:
        session_s: the session simulated; rounds: commands run.
        seconds: per stage (STAGES), its CPU [s]; total_s: the command's CPU (user +
            system, from the kernel), share: per stage, seconds / total_s.
    """

    session_s: float
    rounds: int
    seconds: dict[str, float]
    total_s: float
    share: dict[str, float]


def simulate_stages(session_s: float, out_dir: Path) -> tuple[dict[str, float], float]:
    """(CPU per stage, the process's whole CPU) of one spaceball simulate command."""
    from coordtool.bench.memory import child_process  # not at the top: the child imports this

    split = out_dir.with_name(out_dir.name + ".stages.json")
    cmd = [sys.executable, "-m", "coordtool.bench.stages", "--child", str(split), "--"]
    cmd += ["simulate", "--scenario", "spaceball", "--duration", str(session_s)]
    cpu = child_process([*cmd, "--out", str(out_dir)], " ".join(cmd)).cpu_s
    seconds = json.loads(split.read_text())
    split.unlink()
    seconds["exit"] = cpu - sum(seconds.values())
    return seconds, cpu


def stage_split(session_s: float, out_dir: Path, rounds: int = 3) -> StageSplit:
    """simulate's CPU by stage, the least of each stage over rounds commands."""
    best: dict[str, float] = {}
    total = float("inf")
    for _ in range(rounds):
        seconds, cpu = simulate_stages(session_s, out_dir)
        total = min(total, cpu)
        for stage in STAGES:
            best[stage] = min(best.get(stage, float("inf")), seconds.get(stage, 0.0))
    return StageSplit(session_s, rounds, best, total, {k: v / total for k, v in best.items()})


def stages_row(split: dict[str, Any]) -> tuple[str, str]:
    """The bench table's row of a StageSplit (as bench.json holds it)."""
    return (
        f"simulate {split['session_s']:.0f} s, CPU by stage (of {split['total_s']:.2f} s)",
        ", ".join(f"{k} {100 * v:.0f} %" for k, v in split["share"].items()),
    )


def main(argv: list[str] | None = None) -> None:
    """--child OUT -- ARGS: one command's stages; else: the split of a spaceball session."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--child", type=Path)
    parser.add_argument("--session", type=float, default=600.0)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path, help="the commands' results (default: a temp dir)")
    parser.add_argument("args", nargs="*")
    ns = parser.parse_args(argv)
    if ns.child is not None:
        _child(ns.child, ns.args)
        return
    if ns.out is not None:
        split = stage_split(ns.session, ns.out, ns.rounds)
    else:
        with tempfile.TemporaryDirectory(prefix="coordtool-stages-") as tmp:
            split = stage_split(ns.session, Path(tmp) / "run", ns.rounds)
    for stage in STAGES:
        print(f"{stage:>15} {split.seconds[stage]:7.3f} s {100 * split.share[stage]:5.1f} %")
    print(f"{'total':>15} {split.total_s:7.3f} s")


if __name__ == "__main__":
    main()

"""Bench: what writing costs of a streamed run, and a long replay's time and memory."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass
from pathlib import Path

from coordtool.core.control import DEFAULT_CONTROLLERS
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import stream_controller
from coordtool.core.metrics import MetricsAccumulator, TimeReferenceStream
from coordtool.core.trace import ControllerTrace
from coordtool.results.schema import LOG_FILE
from coordtool.results.stream import run_to_dir
from coordtool.scenarios import build_inputs, load_scenario

__all__ = [
    "ProcessRun",
    "WritingShare",
    "child_process",
    "cli_process",
    "replay_pair",
    "writing_share",
    "writing_share_process",
]


@dataclass(frozen=True, slots=True)
class ProcessRun:
    """Wall time, peak resident memory and CPU time (user + system) of one child process."""

    wall_s: float
    peak_rss_mib: float
    cpu_s: float = 0.0


def child_process(cmd: Sequence[str], what: str) -> ProcessRun:
    """Run cmd as a child process, its output discarded: its wall time, peak RSS and CPU.

    Raises:
        RuntimeError: it failed (``what`` and its stderr in the message).
    """
    start = time.perf_counter()
    with tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=err)
        _, status, usage = os.wait4(proc.pid, 0)
        wall = time.perf_counter() - start
        if status != 0:
            err.seek(0)
            raise RuntimeError(f"{what} failed: {err.read()!r}")
    return ProcessRun(wall, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime)


def cli_process(*args: str) -> ProcessRun:
    """Run `coordtool ARGS` in this interpreter as its own process: its wall time and peak RSS.

    Raises:
        RuntimeError: the command failed (its stderr in the message).
    """
    cmd = [sys.executable, "-c", "from coordtool.app.entry import main; main()", *args]
    return child_process(cmd, f"coordtool {' '.join(args)}")


class _MetricsOnly:
    """A TraceSink that only accumulates the metrics (what a run costs without its files)."""

    def __init__(self, accumulator: MetricsAccumulator) -> None:
        self.accumulator = accumulator

    def write(self, block: ControllerTrace) -> None:
        self.accumulator.add(block)


@dataclass(frozen=True, slots=True)
class WritingShare:
    """A streamed run with its files against the same run computing its metrics only.

    Both are CPU times of this process (its threads included: zstd compresses in threads),
    which other processes on the machine change far less than wall time; the two are run
    alternately, rounds times each, and the least of each kept.

    Attributes:
        session_s: the session; with_files_s: run_to_dir (the three files written);
        metrics_only_s: the same controllers streamed into metrics-only sinks.
        share: (with_files_s - metrics_only_s) / with_files_s, writing's part of the run.
        steps: control steps of all controllers; writing_us_per_step: writing's CPU per step.
        log_bytes: size of log.mcap.
    """

    session_s: float
    with_files_s: float
    metrics_only_s: float
    share: float
    steps: int = 0
    writing_us_per_step: float = 0.0
    log_bytes: int = 0


def writing_share(
    robot: MobileManipulator, session_s: float, out_dir: Path, rounds: int = 2
) -> WritingShare:
    """Writing's share of a streamed spaceball run, the two runs side by side in this process.

    Each round's files go to a new out_dir, as a command writes its own; the previous
    round's folder is removed before the clock starts. Replacing it would add the removal
    of its 97 MB of files to writing (a 600 s run with its files took 0.771-0.781 s of CPU
    replacing a folder, 0.762-0.771 s writing a new one; 5 rounds alternated).
    """
    scenario = load_scenario("spaceball")
    inputs = build_inputs(scenario, robot, duration_s=session_s)
    plant, control = scenario.plant, scenario.controller
    bare, full, steps = float("inf"), float("inf"), 0
    for _ in range(rounds):
        start = time.process_time()
        for name in DEFAULT_CONTROLLERS:
            acc = MetricsAccumulator(
                inputs.window_s, TimeReferenceStream(robot, control, inputs), robot
            )
            run = stream_controller(name, robot, plant, control, inputs, _MetricsOnly(acc))
            acc.result(run.tail_s)
        bare = min(bare, time.process_time() - start)
        shutil.rmtree(out_dir, ignore_errors=True)  # a new folder, as a command writes
        start = time.process_time()
        summary = run_to_dir(robot, plant, control, inputs, out_dir)
        full = min(full, time.process_time() - start)
        steps = sum(r.steps for r in summary.runs)
    log_bytes = (out_dir / LOG_FILE).stat().st_size
    writing = full - bare
    return WritingShare(
        session_s, full, bare, writing / full, steps, writing / steps * 1e6, log_bytes
    )


def writing_share_process(session_s: float, out_dir: Path, rounds: int = 2) -> WritingShare:
    """writing_share of the shipped robot, measured in a process of its own set up as the CLI
    sets up a command (app.process.command_process before anything imports pyarrow), so
    writing costs there what it costs in the command it is compared with.

    Raises:
        RuntimeError: the child failed (its stderr in the message).
    """
    code = (
        "import sys; from coordtool.app.process import command_process; "
        "command_process(); from coordtool.bench.memory import _print_writing_share; "
        "_print_writing_share(float(sys.argv[1]), sys.argv[2], int(sys.argv[3]))"
    )
    cmd = [sys.executable, "-c", code, str(session_s), str(out_dir), str(rounds)]
    done = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"writing share of a {session_s} s run failed: {done.stderr!r}")
    return WritingShare(**json.loads(done.stdout))


def _print_writing_share(session_s: float, out_dir: str, rounds: int) -> None:
    """The child of writing_share_process: its figures as JSON on stdout."""
    from coordtool.settings.robot import load_robot

    share = writing_share(load_robot(), session_s, Path(out_dir), rounds)
    print(json.dumps(asdict(share)))


def replay_pair(folder: Path, short_s: float, long_s: float) -> dict[str, object]:
    """`coordtool replay` of folder/short/log.mcap and folder/long/log.mcap, one after the
    other, each its own process: wall time and peak RSS of each, and their ratios.

    The logs are those simulate wrote of sessions of short_s and long_s seconds.
    """
    runs = {
        key: cli_process(
            "replay", str(folder / key / "log.mcap"), "--out", str(folder / f"replay-{key}")
        )
        for key in ("short", "long")
    }
    short, long = runs["short"], runs["long"]
    return {
        "short": {"session_s": short_s, **asdict(short)},
        "long": {"session_s": long_s, **asdict(long)},
        "long_over_short": long.wall_s / short.wall_s,
        "long_over_short_peak_rss": long.peak_rss_mib / short.peak_rss_mib,
    }

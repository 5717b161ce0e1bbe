"""Workers made ready before a sweep: the files it reads checked on each, the robots built."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from coordtool.errors import CoordtoolError
from coordtool.settings.robot import load_robot_config
from coordtool.sweep.resolve import cached_robot
from coordtool.sweep.spec import RunSpec, SourceKind

__all__ = ["check_and_warm", "prepare_workers", "worker_files"]


def worker_files(specs: Sequence[RunSpec]) -> tuple[str, ...]:
    """Every file the runs read on a worker: robot TOMLs and their URDFs, scenario files, logs.

    Built-in scenarios and the shipped robot are in the package and are not listed.
    """
    files: dict[str, None] = {}
    for robot in dict.fromkeys(spec.robot for spec in specs):
        if robot is not None:
            files[robot] = None
            with contextlib.suppress(CoordtoolError):  # a bad robot file fails its runs
                files[str(load_robot_config(Path(robot)).urdf_path)] = None
    for source in dict.fromkeys(spec.source for spec in specs):
        if source.kind is SourceKind.LOG or Path(source.location).is_absolute():
            files[source.location] = None
    return tuple(files)


def check_and_warm(files: Sequence[str], robots: Sequence[str | None]) -> tuple[str, ...]:
    """Run on every worker: the files it cannot read, after building the sweep's robots.

    The robots are kept by the worker's cache, so no run pays for building one.
    """
    unreadable = tuple(f for f in files if not (os.path.exists(f) and os.access(f, os.R_OK)))
    for robot in robots:
        with contextlib.suppress(CoordtoolError):  # recorded as the failed rows of its runs
            cached_robot(robot)
    return unreadable


def prepare_workers(client: object, specs: Sequence[RunSpec]) -> int:
    """Check that every worker now in the cluster reads the sweep's files, and warm it.

    Args:
        client: a ``dask.distributed.Client``.
        specs: the runs about to be submitted.

    Returns:
        The number of workers checked.

    Raises:
        CoordtoolError: a worker cannot read a file (one line: the worker and the file).
    """
    files = worker_files(specs)
    robots = tuple(dict.fromkeys(spec.robot for spec in specs))
    answers: Mapping[str, tuple[str, ...]] = client.run(check_and_warm, files, robots)  # type: ignore[attr-defined]
    for worker, unreadable in sorted(answers.items()):
        if unreadable:
            raise CoordtoolError(
                f"worker {worker}: cannot read {unreadable[0]}; every worker needs the "
                "sweep's robot, scenario and log files at the same path (e.g. a shared file "
                "system), see docs/sweep.md"
            )
    return len(answers)

"""``coordtool sweep`` as one library call: SWEEP.toml in, DIR/sweep.parquet out."""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from coordtool.atomic import write_atomic
from coordtool.errors import BadConfigError, CoordtoolError
from coordtool.settings.tables import read_toml
from coordtool.sweep.engine import ClusterOptions, RunProgress, open_client, run_specs
from coordtool.sweep.expand import MAX_RUNS, expand
from coordtool.sweep.labels import Labels, check_labels, label_of
from coordtool.sweep.parse import load_plan, plan_controllers
from coordtool.sweep.plans import plan_file
from coordtool.sweep.resolve import check_plan
from coordtool.sweep.spec import SweepPlan
from coordtool.sweep.store import SWEEP_FILE, SweepStore, finished_run_ids, has_sweep_rows
from coordtool.sweep.workers import prepare_workers

__all__ = ["PLAN_COPY", "SweepOptions", "SweepOutcome", "sweep_to_dir"]

PLAN_COPY = "sweep.toml"

_LABELLED = ("out_dir", "resume", "max_runs")  # the fields SweepOptions.labels may name


@dataclass(frozen=True, slots=True)
class SweepOptions:
    """`coordtool sweep` options.

    Attributes:
        plan: the SWEEP.toml file, or the name of a shipped plan (``BUILTIN_PLANS``).
        out_dir: the sweep directory (DIR/sweep.parquet).
        cluster: local cluster size or an existing scheduler.
        resume: skip runs already finished ok in out_dir (failed runs are run again).
        max_runs: the most runs the plan may expand into (``MAX_RUNS`` by default).
        labels: (field, text) pairs: how messages name ``out_dir``, ``resume`` and
            ``max_runs`` where not by these names, e.g. the command line's flags (the
            cluster's own are ``cluster.labels``).
    """

    plan: Path
    out_dir: Path
    cluster: ClusterOptions = field(default_factory=ClusterOptions)
    resume: bool = False
    max_runs: int = MAX_RUNS
    labels: Labels = ()

    def __post_init__(self) -> None:
        check_labels(self.labels, _LABELLED)
        if self.max_runs < 1:
            raise BadConfigError(
                f"{self.label('max_runs')} {self.max_runs}: expected an integer >= 1"
            )

    def label(self, name: str) -> str:
        """How messages name the field ``name``."""
        return label_of(self.labels, name)


@dataclass(frozen=True, slots=True)
class SweepOutcome:
    """What a sweep did.

    Attributes:
        runs: runs in the plan; skipped: already done (resume); ran: run now;
        failed: of those, how many failed; rows: rows now in sweep.parquet.
    """

    runs: int
    skipped: int
    ran: int
    failed: int
    rows: int
    path: Path


def _copy_plan(plan: Path, out_dir: Path) -> None:
    target = out_dir / PLAN_COPY
    try:
        write_atomic(target, plan.read_bytes())
    except OSError as err:
        raise CoordtoolError(f"{out_dir}: cannot write {PLAN_COPY} ({err})") from err


def _check_same_controllers(plan: SweepPlan, options: SweepOptions) -> None:
    """Refuse to resume a sweep whose rows are of other controllers than the plan's.

    Run ids do not cover the controllers (the ids of earlier sweeps stay valid), so a run
    finished with other controllers would be skipped and its rows mixed with the new ones.
    The controllers of the rows are those of the plan copy written beside them. Compared
    as sets of names as written (the order of the rows does not depend on theirs).

    Raises:
        BadConfigError: they differ, or the directory holds rows but no plan copy.
    """
    out_dir = Path(options.out_dir)
    resume, out = options.label("resume"), options.label("out_dir")
    copy = out_dir / PLAN_COPY
    if not copy.is_file():
        raise BadConfigError(
            f"{resume} {out_dir}: holds sweep rows but no {PLAN_COPY}; expected it beside "
            f"them (it names the rows' controllers): choose another {out}"
        )
    stored = plan_controllers(read_toml(copy), str(copy))
    if set(stored) != set(plan.controllers):
        raise BadConfigError(
            f"{resume} {out_dir}: its runs are of controllers {', '.join(stored)} ({copy}), "
            f"{plan.path} names {', '.join(plan.controllers)}; expected the same controllers "
            f"(run ids do not cover them): choose another {out}"
        )


def sweep_to_dir(
    options: SweepOptions,
    on_total: Callable[[int], None] | None = None,
    on_run: Callable[[RunProgress], None] | None = None,
) -> SweepOutcome:
    """Expand a SWEEP.toml, check it, and run what is not done yet into out_dir.

    Args:
        options: the plan, the output and the cluster.
        on_total: told how many runs will run now (for a progress bar).
        on_run: told after each finished run.

    Raises:
        BadConfigError: the plan is invalid (nothing is started or written), out_dir
            already holds a sweep and ``resume`` is off, or ``resume`` is on and its rows
            are of other controllers than the plan's (nothing is run or written).
    """
    plan_path = plan_file(options.plan)
    plan = load_plan(plan_path)
    specs = expand(plan, options.max_runs, options.label("max_runs"))
    check_plan(plan, specs)
    out_dir = Path(options.out_dir)
    out, resume = options.label("out_dir"), options.label("resume")
    if not options.resume and (out_dir / SWEEP_FILE).exists():
        raise BadConfigError(
            f"{out} {out_dir}: already holds {SWEEP_FILE}; pass {resume} to continue that "
            f"sweep, or choose another {out}"
        )
    if has_sweep_rows(out_dir) and not options.resume:
        raise BadConfigError(
            f"{out} {out_dir}: holds rows of an unfinished sweep; pass {resume} to continue it"
        )
    if options.resume and has_sweep_rows(out_dir):
        _check_same_controllers(plan, options)
    done = finished_run_ids(out_dir) if options.resume else frozenset()
    todo = tuple(spec for spec in specs if spec.run_id not in done)
    # Connect (or start the local cluster) before touching out_dir: a scheduler that cannot
    # be reached leaves nothing behind.
    with open_client(options.cluster) if todo else contextlib.nullcontext() as client:
        # a worker that cannot read the files: nothing written
        workers = None if client is None else prepare_workers(client, todo)
        store = SweepStore(out_dir)
        _copy_plan(plan_path, out_dir)
        if on_total is not None:
            on_total(len(todo))
        failed = run_specs(todo, store, options.cluster, on_run, client=client, workers=workers)
    rows = store.compact()
    return SweepOutcome(len(specs), len(specs) - len(todo), len(todo), failed, rows, store.path)

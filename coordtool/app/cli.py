"""The coordtool command line: each command parses options, calls one library function, prints."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer

from coordtool.app.console import (
    console,
    err_console,
    print_log_summary,
    print_metrics,
    progress_enabled,
    sweep_progress,
)
from coordtool.app.flags import CLUSTER_FLAGS, SWEEP_FLAGS
from coordtool.app.options import (
    BaseFrameOpt,
    BaseFromOpt,
    BlocksOpt,
    ControllersOpt,
    IdealOpt,
    JointMapOpt,
    JointsTopicOpt,
    LogArg,
    NoEventsOpt,
    OdomTopicOpt,
    OutOpt,
    RateOpt,
    RobotOpt,
    TfRateOpt,
    TwistTopicOpt,
    WheelsTopicOpt,
    choice,
    event_options,
    read_options,
    with_progress,
)
from coordtool.app.outputs import OutKind, check_not_input, check_out, made_parents
from coordtool.app.process import command_process
from coordtool.app.robot_cli import robot_app
from coordtool.errors import CoordtoolError
from coordtool.logs.run_topics import DEFAULT_TF_RATE_HZ
from coordtool.settings.robot import load_robot
from coordtool.sweep.expand import MAX_RUNS
from coordtool.sweep.plans import BUILTIN_PLANS

_PLAN_NAMES = ", ".join(BUILTIN_PLANS)


app = typer.Typer(
    name="coordtool",
    help="Coordinate a nonholonomic mobile base and an on-board arm: simulate, replay, report.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

app.add_typer(robot_app, name="robot")

_DEBUG = {"on": False}


@app.callback()
def _root(
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks on errors.")] = False,
) -> None:
    _DEBUG["on"] = debug


def _usage_line(err: typer.TyperException) -> str:
    """click's message of a usage error as one `error: ...` line with a --help hint."""
    message = " ".join(err.format_message().split())
    ctx = getattr(err, "ctx", None)
    command = ctx.command_path if ctx is not None else "coordtool"
    return f"error: {message} (see '{command} --help')"


def main() -> None:
    """Entry point: run the app, turning CoordtoolError into one `error: ...` line, exit 1.

    Usage errors (an unknown option, ``--seed abc``) are one line too, with a ``--help``
    hint, exit 1; Ctrl-C exits 130.
    """
    command_process()
    try:
        status = app(standalone_mode=False, prog_name="coordtool")
    except CoordtoolError as err:
        if _DEBUG["on"]:
            raise
        text = " ".join(str(err).splitlines())  # names from a file may hold line breaks
        err_console.print(f"error: {text}", markup=False, highlight=False, soft_wrap=True)
        sys.exit(1)
    except typer.Exit as err:
        sys.exit(err.exit_code)
    except typer.Abort:
        err_console.print("error: aborted", markup=False, highlight=False)
        sys.exit(1)
    except KeyboardInterrupt:
        err_console.print("error: interrupted", markup=False, highlight=False)
        sys.exit(130)
    except typer.TyperException as err:  # typer's (vendored click's) usage errors
        if type(err).__name__ == "NoArgsIsHelpError":  # bare `coordtool`: the help text
            err.show()  # type: ignore[attr-defined]
            sys.exit(err.exit_code)
        err_console.print(_usage_line(err), markup=False, highlight=False, soft_wrap=True)
        sys.exit(1)
    if status == 130:  # click turns Ctrl-C into a returned 130 when not standalone
        err_console.print("error: interrupted", markup=False, highlight=False)
        sys.exit(130)
    if isinstance(status, int) and status:
        sys.exit(status)


@app.command()
def simulate(
    out: OutOpt,
    scenario: Annotated[
        str, typer.Option(help="straight-line, spaceball, or a TOML file.")
    ] = "straight-line",
    duration: Annotated[float | None, typer.Option(help="Session length [s].")] = None,
    seed: Annotated[
        int | None, typer.Option(help="Seed of the operator and the plant noise.")
    ] = None,
    controllers: ControllersOpt = None,
    block: BlocksOpt = None,
    no_events: NoEventsOpt = False,
    ideal: IdealOpt = False,
    rate: RateOpt = None,
    robot: RobotOpt = None,
    tf_rate: TfRateOpt = DEFAULT_TF_RATE_HZ,
) -> None:
    """Simulate the controllers on a scenario; write metrics.json, timeseries.parquet, log.mcap."""
    from coordtool.app.jobs import SimulateOptions, simulate_to_dir

    check_out(out, "--out", OutKind.FOLDER, "runs/straight-line")

    options = SimulateOptions(
        scenario=scenario,
        duration_s=duration,
        seed=seed,
        events=event_options(controllers, block, no_events, ideal, rate, robot),
        tf_rate_hz=tf_rate,
    )
    with made_parents(out, "--out"):
        result = with_progress(lambda step, total: simulate_to_dir(options, out, step, total))
    print_metrics(result)
    console.print(f"wrote {out}/metrics.json, timeseries.parquet, log.mcap")


@app.command()
def info(
    log: LogArg,
    robot: Annotated[Path | None, typer.Option(help="Robot TOML naming the joints.")] = None,
    twist_topic: TwistTopicOpt = None,
    joints_topic: JointsTopicOpt = None,
    wheels_topic: WheelsTopicOpt = None,
    odom_topic: OdomTopicOpt = None,
    joint_map: JointMapOpt = None,
    base_from: BaseFromOpt = "auto",
    base_frame: BaseFrameOpt = None,
) -> None:
    """Describe a log: topics, rates, time range, what coordtool would use, what is missing."""
    from coordtool.logs.info import describe_log

    options = read_options(
        load_robot(robot), twist_topic, joints_topic, wheels_topic, odom_topic, joint_map,
        base_from, base_frame,
    )  # fmt: skip
    print_log_summary(describe_log(log, options))


@app.command()
def replay(
    log: LogArg,
    out: OutOpt,
    controllers: ControllersOpt = None,
    block: BlocksOpt = None,
    no_events: NoEventsOpt = False,
    ideal: IdealOpt = False,
    robot: RobotOpt = None,
    rate: RateOpt = None,
    identify: Annotated[
        bool,
        typer.Option("--identify", help="Fit lags, turning efficiency and blockages from the log."),
    ] = False,
    twist_topic: TwistTopicOpt = None,
    joints_topic: JointsTopicOpt = None,
    wheels_topic: WheelsTopicOpt = None,
    odom_topic: OdomTopicOpt = None,
    command_frame: Annotated[
        str,
        typer.Option(help="Frame of the logged twists: auto (from frame_id), world, base or tool."),
    ] = "auto",
    scale: Annotated[float, typer.Option(help="Factor on every logged twist.")] = 1.0,
    time: Annotated[
        str,
        typer.Option(
            "--time",
            help="Message times: header (per topic: its stamps, log times if all zero) or log.",
        ),
    ] = "header",
    seed: Annotated[int, typer.Option(help="Seed of the plant noise.")] = 0,
    joint_map: JointMapOpt = None,
    base_from: BaseFromOpt = "auto",
    base_frame: BaseFrameOpt = None,
    tf_rate: TfRateOpt = DEFAULT_TF_RATE_HZ,
) -> None:
    """Rerun the controllers on a recorded session; write the same outputs as simulate."""
    from coordtool.app.replay_job import ReplayOptions, replay_to_dir
    from coordtool.logs import BaseFrom, TimeSource
    from coordtool.logs.jointnames import parse_joint_map
    from coordtool.replay.inputs import CommandFrame

    check_out(out, "--out", OutKind.FOLDER, "runs/replay")
    frame = choice("--command-frame", command_frame, CommandFrame)
    time_source = choice("--time", time, TimeSource)
    options = ReplayOptions(
        events=event_options(controllers, block, no_events, ideal, rate, robot),
        identify=identify,
        twist_topic=twist_topic,
        joints_topic=joints_topic,
        wheels_topic=wheels_topic,
        odom_topic=odom_topic,
        command_frame=frame,
        scale=scale,
        time_source=time_source,
        seed=seed,
        joint_map=parse_joint_map(joint_map or ()),
        base_from=choice("--base-from", base_from, BaseFrom),
        base_frame=base_frame,
        tf_rate_hz=tf_rate,
    )
    with made_parents(out, "--out"):
        outcome = with_progress(lambda step, total: replay_to_dir(options, log, out, step, total))
    for line in (
        *(f"note: {n}" for n in outcome.notes),
        *(() if outcome.identified is None else outcome.identified.lines()),
    ):
        console.print(line, markup=False, highlight=False, soft_wrap=True)
    print_metrics(outcome.result)
    console.print(
        f"wrote {out}/metrics.json, timeseries.parquet, log.mcap",
        markup=False,
        highlight=False,
        soft_wrap=True,
    )


@app.command()
def report(
    dirs: Annotated[list[Path], typer.Argument(help="Result directories of simulate or replay.")],
    html: Annotated[Path, typer.Option("--html", help="The HTML file to write.")],
    png: Annotated[
        Path | None, typer.Option("--png", help="Also write every figure as 300 dpi PNG here.")
    ] = None,
) -> None:
    """Write one self-contained HTML report of one or more result directories."""
    from coordtool.app.jobs import report_to_file

    check_out(html, "--html", OutKind.FILE, "report.html")
    check_not_input(html, "--html", dirs)
    if png is not None:
        check_out(png, "--png", OutKind.FOLDER, "figures")

    with made_parents(html, "--html"), made_parents(png, "--png"):
        summary = report_to_file(dirs, html, png_dir=png)
    if summary.png_paths:
        console.print(f"wrote {len(summary.png_paths)} PNG figures to {png}", highlight=False)
    console.print(
        f"wrote {summary.html_path} ({summary.html_bytes / 1e6:.2f} MB, "
        f"{summary.figure_count} figures)",
        highlight=False,
        soft_wrap=True,
    )


@app.command()
def record(
    out: Annotated[Path, typer.Option("--out", help="The .mcap file to write.")],
    spacenav: Annotated[
        bool, typer.Option("--spacenav", help="Read a SpaceMouse through spacenavd (required).")
    ] = False,
    socket: Annotated[
        Path | None,
        typer.Option(help="spacenavd's socket (default: $SPNAV_SOCKET, else /var/run/spnav.sock)."),
    ] = None,
    duration: Annotated[float | None, typer.Option(help="Stop after S seconds.")] = None,
    controller: Annotated[
        str | None,
        typer.Option(
            help="A controller (built-in, entry point or module:Class; default perceptive) "
            "or both (the paper's two)."
        ),
    ] = None,
    config: Annotated[
        Path | None,
        typer.Option(help="Record TOML: mapping, buttons, rate, plant (docs/record.md)."),
    ] = None,
    robot: RobotOpt = None,
    tf_rate: TfRateOpt = DEFAULT_TF_RATE_HZ,
) -> None:
    """Drive the simulated robot live with a SpaceMouse; log it as MCAP for replay and report."""
    from rich.live import Live
    from rich.text import Text

    from coordtool.live import RecordOptions, record_to_mcap, status_line, summary_lines

    check_out(out, "--out", OutKind.FILE, "session.mcap")

    if not spacenav:
        raise typer.BadParameter("give --spacenav (the only input record supports)")
    options = RecordOptions(
        socket=socket,
        duration_s=duration,
        controller=controller,
        config=config,
        robot=robot,
        tf_rate_hz=tf_rate,
    )
    with made_parents(out, "--out"):
        if progress_enabled():
            with Live(
                Text("connecting to spacenavd..."),
                console=err_console,
                refresh_per_second=10,
                transient=True,
            ) as live:
                recording = record_to_mcap(
                    options,
                    out,
                    on_status=lambda s: live.update(Text(status_line(s))),
                    on_writing=lambda r: live.update(Text(f"writing {out} ({r.steps} steps)...")),
                )
        else:
            recording = record_to_mcap(options, out)
    for line in summary_lines(recording):
        console.print(line, markup=False, highlight=False, soft_wrap=True)
    console.print(f"wrote {out}", markup=False, highlight=False)


@app.command()
def sweep(
    plan: Annotated[
        str,
        typer.Argument(
            help=f"SWEEP.toml: what to run, what to vary; or a shipped plan: {_PLAN_NAMES}."
        ),
    ],
    out: Annotated[Path, typer.Option("--out", help="Sweep directory (DIR/sweep.parquet).")],
    workers: Annotated[
        int | None, typer.Option(help="Local Dask cluster size (default: one per core).")
    ] = None,
    scheduler: Annotated[
        str | None, typer.Option(help="Submit to an existing Dask scheduler, tcp://HOST:PORT.")
    ] = None,
    resume: Annotated[bool, typer.Option("--resume", help="Skip runs already in DIR.")] = False,
    max_runs: Annotated[
        int, typer.Option("--max-runs", help="Refuse a plan of more runs than this.")
    ] = MAX_RUNS,
) -> None:
    """Run a parameter sweep on Dask; write DIR/sweep.parquet (docs/sweep.md)."""
    from coordtool.sweep import ClusterOptions, SweepOptions, start_worker_server, sweep_to_dir

    check_out(out, "--out", OutKind.FOLDER, "sweeps/first")

    cluster = ClusterOptions(workers=workers, scheduler=scheduler, labels=CLUSTER_FLAGS)
    options = SweepOptions(Path(plan), out, cluster, resume, max_runs, labels=SWEEP_FLAGS)
    if scheduler is None:  # before the progress bar's thread: the local workers' server is
        start_worker_server()  # then a fork of this process, with everything imported
    try:
        with made_parents(out, "--out"):
            if progress_enabled():
                bar, on_total, on_run = sweep_progress()
                with bar:
                    outcome = sweep_to_dir(options, on_total=on_total, on_run=on_run)
            else:
                outcome = sweep_to_dir(options)
    except KeyboardInterrupt:  # typer would turn it into a silent return; exit 130 here
        err_console.print(
            f"error: interrupted; finished runs are in {out}/sweep.parquet, --resume continues",
            markup=False,
            highlight=False,
            soft_wrap=True,
        )
        sys.exit(130)
    console.print(f"{outcome.runs} runs: {outcome.skipped} already done, {outcome.ran} run, "
                  f"{outcome.failed} failed; wrote {outcome.path} ({outcome.rows} rows)",
                  markup=False, highlight=False, soft_wrap=True)  # fmt: skip
    if outcome.failed:  # the rows are written; the status says not every run finished
        raise CoordtoolError(
            f"{outcome.failed} of {outcome.ran} runs failed; their errors are the rows of "
            f"status 'failed' in {outcome.path}; --resume runs them again"
        )

"""`make bench`: closed-loop speed against a Pinocchio floor, simulate's time and memory, I/O."""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pinocchio as pin

from coordtool.bench.memory import ProcessRun, cli_process
from coordtool.bench.rtb import rtb_figures, rtb_row, rtb_step
from coordtool.bench.stages import stage_split, stages_row
from coordtool.core.control import DEFAULT_CONTROLLERS
from coordtool.core.kinematics import MobileManipulator
from coordtool.core.loop import run_controller
from coordtool.scenarios import build_inputs, load_scenario
from coordtool.settings.robot import load_robot

__all__ = ["floor_step_s", "loop_step_s", "main", "simulate_process", "step_figures"]


def floor_step_s(robot: MobileManipulator, steps: int = 20_000) -> float:
    """Seconds per step of the floor: arm FK + frame Jacobian (Pinocchio) + one 6x9 solve."""
    model, data = robot.model, robot.model.createData()
    frame = model.getFrameId(robot.config.ee_frame)
    rng = np.random.default_rng(0)
    qs = robot.home + 0.1 * rng.standard_normal((steps, robot.n_joints))
    J = np.empty((6, 9))
    J[:, :2] = 0.3
    rhs = np.ones(6)
    start = time.perf_counter()
    for q in qs:
        # Pinocchio's cheapest route to both: one pass along the frame's support
        J[:, 2:] = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        data.oMf[frame].homogeneous  # noqa: B018  (the pose, as the loop reads it)
        np.linalg.solve(J @ J.T, rhs)
    return (time.perf_counter() - start) / steps


def loop_step_s(
    robot: MobileManipulator, controller: str, duration_s: float, compiled: bool = True
) -> tuple[int, float]:
    """(steps, seconds per closed-loop step) of one controller on the spaceball scenario.

    A step is everything the loop does per period: the controller (and its plan), the
    plant, the contour tracker and the recording. compiled=False steps the Python
    ClosedLoop (the reference) instead of the compiled loop.
    """
    scenario = load_scenario("spaceball")
    inputs = build_inputs(scenario, robot, duration_s=duration_s)
    start = time.perf_counter()
    trace = run_controller(
        controller, robot, scenario.plant, scenario.controller, inputs, compiled=compiled
    )
    return trace.steps, (time.perf_counter() - start) / trace.steps


def step_figures(
    robot: MobileManipulator, rounds: int = 3, duration_s: float = 60.0
) -> tuple[float, dict[str, dict[str, float]]]:
    """The floor and every default controller's step, measured side by side.

    Each round measures the floor, then per controller the compiled loop, the Python
    ClosedLoop and the Python loop on Pinocchio's Python API, one after the other; each
    figure is its minimum over the rounds (the least disturbed by the machine's load).

    Returns:
        (floor [s/step], per controller its figures).
    """
    python_kin = MobileManipulator(robot.config, robot.model, robot.urdf_text, compiled=False)
    floors: list[float] = []
    runs: dict[str, dict[str, list[float]]] = {
        name: {"compiled": [], "python": [], "python_kin": []} for name in DEFAULT_CONTROLLERS
    }
    steps: dict[str, int] = {}
    for _ in range(rounds):
        floors.append(floor_step_s(robot, 5_000))
        for name, got in runs.items():
            steps[name], per = loop_step_s(robot, name, duration_s)
            got["compiled"].append(per)
            got["python"].append(loop_step_s(robot, name, duration_s, compiled=False)[1])
            got["python_kin"].append(loop_step_s(python_kin, name, duration_s, False)[1])
    floor = min(floors)
    figures = {}
    for name, got in runs.items():
        per, per_py, per_kin = (min(got[key]) for key in ("compiled", "python", "python_kin"))
        figures[name] = {
            "steps": steps[name],
            "us_per_step": per * 1e6,
            "steps_per_s": 1.0 / per,
            "ratio_to_floor": per / floor,
            "python_loop_us_per_step": per_py * 1e6,
            "python_loop_ratio_to_floor": per_py / floor,
            "python_loop_over_compiled": per_py / per,
            "python_kinematics_us_per_step": per_kin * 1e6,
            "python_kinematics_over_python_loop": per_kin / per_py,
        }
    return floor, figures


def simulate_process(duration_s: float, out_dir: Path) -> ProcessRun:
    """Run `coordtool simulate` on the spaceball scenario as its own process."""
    return cli_process(
        "simulate", "--scenario", "spaceball", "--duration", str(duration_s), "--out", str(out_dir)
    )


def main(argv: list[str] | None = None) -> None:
    """Measure everything in one run, print a table, write bench.json."""
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", type=Path, default=Path("bench.json"))
    parser.add_argument("--quick", action="store_true", help="short sessions (a smoke run)")
    parser.add_argument(
        "--rtb-python",
        help="the Python of a venv with roboticstoolbox-python (make bench: .venv-rtb)",
    )
    args = parser.parse_args(argv)
    short, long = (60.0, 300.0) if args.quick else (600.0, 3600.0)
    robot = load_robot()
    results: dict[str, object] = {
        "machine": {"cpus": os.cpu_count(), "load_1min": os.getloadavg()[0]}
    }

    def say(text: str) -> None:
        print(text, file=sys.stderr, flush=True)

    say("floor and controller steps, side by side ...")
    floor, steps = step_figures(robot)
    results["floor_us_per_step"] = floor * 1e6
    results["closed_loop"] = steps
    say("Robotics Toolbox loop on Frankie ...")
    results["rtb"] = rtb_figures(rtb_step(python=args.rtb_python), floor, steps)

    say(f"both controllers in-process on a {short:.0f} s session ...")
    start = time.perf_counter()
    for name in DEFAULT_CONTROLLERS:
        loop_step_s(robot, name, short)
    results["controllers_session_s"] = {"session_s": short, "wall_s": time.perf_counter() - start}

    with tempfile.TemporaryDirectory(prefix="coordtool-bench-") as tmp:
        say(f"coordtool simulate, {short:.0f} s and {long:.0f} s sessions ...")
        # the long one first: the short one's CPU divides writing's, measured next
        b = simulate_process(long, Path(tmp) / "long")
        a = simulate_process(short, Path(tmp) / "short")
        results["simulate"] = {
            "short": {"session_s": short, **asdict(a)},
            "long": {"session_s": long, **asdict(b)},
            "long_over_short": b.wall_s / a.wall_s,
            "long_over_short_peak_rss": b.peak_rss_mib / a.peak_rss_mib,
        }
        from coordtool.bench.memory import replay_pair, writing_share_process

        say(f"writing's share of a {short:.0f} s run, replays of both logs ...")
        # 4 rounds: this machine's speed drifts by 2x within seconds, and the least of each
        # part is its speed when it was fastest
        share = writing_share_process(short, Path(tmp) / "share", rounds=4)
        # of the whole command: its CPU, startup included, the least of the run just before
        # and two just after, as the share's parts are the least of their rounds (one run's
        # noise only inflates it)
        after = [simulate_process(short, Path(tmp) / f"again{i}").cpu_s for i in range(2)]
        command_cpu_s = min(a.cpu_s, *after)
        results["writing_share"] = {
            **asdict(share),
            "of_command": (share.with_files_s - share.metrics_only_s) / command_cpu_s,
            "command_cpu_s": command_cpu_s,
        }
        results["replay"] = replay_pair(Path(tmp), short, long)

        say(f"simulate's CPU by stage, {short:.0f} s session ...")
        results["simulate_stages"] = asdict(stage_split(short, Path(tmp) / "stages"))
        say("log reading ...")
        from coordtool.bench.logs import make_joint_state_log, measure_joint_state_read_rate

        log = make_joint_state_log(Path(tmp) / "joints.mcap")
        rates = measure_joint_state_read_rate(log)
        results["joint_state_read"] = {
            "coordtool_msgs_per_s": rates.coordtool_msgs_per_s,
            "rosbags_msgs_per_s": rates.rosbags_msgs_per_s,
            "ratio": rates.coordtool_msgs_per_s / rates.rosbags_msgs_per_s,
        }
        say("report of two 30 s runs ...")
        from coordtool.bench.report import measure_report_time

        dirs = []
        for seed in (0, 1):
            d = Path(tmp) / f"sb{seed}"
            cli_process("simulate", "--scenario", "spaceball", "--seed", str(seed), "--out", str(d))
            dirs.append(d)
        timing = measure_report_time(dirs)
        results["report"] = {"seconds": timing.seconds, "html_bytes": timing.html_bytes}
    say("sweep engine ...")
    from coordtool.bench.sweep import measure_sweep

    sweep = measure_sweep()
    results["sweep"] = asdict(sweep)

    args.out.write_text(json.dumps(results, indent=2, default=str) + "\n")
    _print_table(results)


def _print_table(r: dict) -> None:
    from rich.console import Console
    from rich.table import Table

    table = Table(title="coordtool bench (one run, this machine)")
    table.add_column("figure")
    table.add_column("value", justify="right")
    table.add_row("load average (1 min) at the start", f"{r['machine']['load_1min']:.2f}")
    table.add_row("floor: FK + Jacobian + 6x9 solve", f"{r['floor_us_per_step']:.1f} us/step")
    for name, s in r["closed_loop"].items():
        table.add_row(
            f"{name} step: compiled loop | Python loop",
            f"{s['us_per_step']:.1f} us ({s['ratio_to_floor']:.2f}x floor) | "
            f"{s['python_loop_us_per_step']:.1f} us ({s['python_loop_ratio_to_floor']:.2f}x)",
        )
        table.add_row(
            f"{name} Python loop, Python kinematics / compiled",
            f"{s['python_kinematics_over_python_loop']:.2f}x",
        )
    table.add_row(*rtb_row(r["rtb"]))
    c = r["controllers_session_s"]
    table.add_row(f"both controllers, {c['session_s']:.0f} s session", f"{c['wall_s']:.2f} s")
    sim = r["simulate"]
    for key in ("short", "long"):
        table.add_row(
            f"simulate {sim[key]['session_s']:.0f} s session",
            f"{sim[key]['wall_s']:.1f} s, {sim[key]['peak_rss_mib']:.0f} MiB peak",
        )
    table.add_row(
        "simulate long / short",
        f"{sim['long_over_short']:.2f}x time, {sim['long_over_short_peak_rss']:.2f}x peak",
    )
    w = r["writing_share"]
    table.add_row(
        f"writing's share of a {w['session_s']:.0f} s run (CPU)",
        f"{100 * w['share']:.0f} % ({w['with_files_s']:.2f} s vs {w['metrics_only_s']:.2f} s), "
        f"{w['writing_us_per_step']:.1f} us/step",
    )
    table.add_row(
        f"writing's share of the {w['session_s']:.0f} s simulate command (CPU)",
        f"{100 * w['of_command']:.0f} % (of {w['command_cpu_s']:.2f} s); "
        f"log.mcap {w['log_bytes'] / 1e6:.1f} MB",
    )
    table.add_row(*stages_row(r["simulate_stages"]))
    rp = r["replay"]
    for key in ("short", "long"):
        table.add_row(
            f"replay of the {rp[key]['session_s']:.0f} s log",
            f"{rp[key]['wall_s']:.1f} s, {rp[key]['peak_rss_mib']:.0f} MiB peak",
        )
    table.add_row(
        "replay long / short",
        f"{rp['long_over_short']:.2f}x time, {rp['long_over_short_peak_rss']:.2f}x peak",
    )
    j = r["joint_state_read"]
    table.add_row(
        "JointState read vs rosbags", f"{j['ratio']:.2f}x ({j['coordtool_msgs_per_s']:.0f} msg/s)"
    )
    table.add_row("report of two 30 s runs", f"{r['report']['seconds']:.2f} s")
    sw = r["sweep"]
    table.add_row(
        "sweep 2 vs 1 workers: ours (engine / CPU per run)",
        f"{sw['controlled_scaling']:.2f}x (target {sw['scaling_target']:.1f}x; engine "
        f"{sw['engine_scaling']:.2f}x, a run's CPU {sw['run_cpu_ratio']:.2f}x beside another)",
    )
    table.add_row(
        "sweep 2 vs 1 workers: whole (machine's share)",
        f"{sw['scaling_ratio']:.2f}x (runs {sw['stretch_ratio']:.2f}x more stretched beside "
        f"another, {sw['run_slowdown']:.2f}x slower; load {sw['load_avg_start']:.1f}-"
        f"{sw['load_avg_1min']:.1f})",
    )
    table.add_row("sweep engine overhead per run", f"{sw['overhead_per_run_s'] * 1e3:.1f} ms")
    table.add_row(
        "sweep cluster start (warm workers)",
        f"{sw['cluster_start_s']:.2f} s (workers' server {sw['server_start']})",
    )
    table.add_row(
        f"sweep plan of {sw['plan_runs']} runs (expand, check, batch)",
        f"{sw['plan_s_per_run'] * 1e6:.0f} us per run",
    )
    Console().print(table)


if __name__ == "__main__":
    main()

"""`coordtool robot init` and `coordtool robot check`: a robot TOML from a URDF, and its check."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from coordtool.app.console import console, err_console
from coordtool.app.outputs import OutKind, check_out, made_parents
from coordtool.atomic import write_atomic
from coordtool.core.home import check_posture, limit_margins, pick_home
from coordtool.core.kinematics import MobileManipulator
from coordtool.errors import BadConfigError
from coordtool.settings.robot import load_robot, robot_from_data
from coordtool.settings.robot_toml import render_robot_toml
from coordtool.settings.urdf import find_wheels, parse_urdf

__all__ = ["robot_app"]

robot_app = typer.Typer(
    help="Make a robot TOML from a vendor URDF, and check one.", no_args_is_help=True
)


def _lock(text: str) -> tuple[str, float]:
    name, sep, value = text.partition("=")
    try:
        number = float(value)
    except ValueError:
        number = math.nan
    if not sep or not name.strip() or not math.isfinite(number):
        raise BadConfigError(f"--lock {text!r}: expected JOINT=VALUE, e.g. torso_lift_joint=0.15")
    return name.strip(), number


def _mount(text: str) -> dict[str, list[float]]:
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (3, 6) or not all(math.isfinite(v) for v in values):
        raise BadConfigError(f"--mount {text!r}: expected X,Y,Z or X,Y,Z,ROLL,PITCH,YAW (m, rad)")
    return {"xyz_m": values[:3], "rpy_rad": values[3:] or [0.0, 0.0, 0.0]}


def _positive(flag: str, value: float | None) -> float | None:
    if value is not None and not (math.isfinite(value) and value > 0):
        raise BadConfigError(f"{flag} {value}: expected a positive number of metres")
    return value


@robot_app.command("init")
def init(
    urdf: Annotated[Path, typer.Argument(help="The robot's URDF (arm alone or whole robot).")],
    ee: Annotated[str, typer.Option("--ee", help="End-effector frame.")],
    out: Annotated[Path, typer.Option("--out", help="Robot TOML to write.")],
    arm_root: Annotated[
        str | None, typer.Option("--arm-root", help="Link the arm starts at.")
    ] = None,
    lock: Annotated[
        list[str] | None, typer.Option("--lock", help="JOINT=VALUE held still (repeatable).")
    ] = None,
    wheel_radius: Annotated[
        float | None, typer.Option("--wheel-radius", help="Wheel radius [m].")
    ] = None,
    track_width: Annotated[
        float | None, typer.Option("--track-width", help="Left-right wheel distance [m].")
    ] = None,
    mount: Annotated[
        str | None,
        typer.Option("--mount", help="Arm root in the base frame: X,Y,Z[,ROLL,PITCH,YAW]."),
    ] = None,
    base_model: Annotated[
        str, typer.Option("--base-model", help="Base: differential or skid-steer.")
    ] = "differential",
    name: Annotated[str | None, typer.Option("--name", help="Robot name.")] = None,
) -> None:
    """Write a commented robot TOML with what the URDF holds and a home posture picked."""
    locks = [_lock(item) for item in lock or ()]
    given = {
        "wheel_radius_m": _positive("--wheel-radius", wheel_radius),
        "track_width_m": _positive("--track-width", track_width),
    }
    check_out(out, "--out", OutKind.FILE, "robot.toml")
    data: dict[str, object] = {
        "name": name or urdf.stem,
        "urdf": str(urdf.resolve()),
        "ee_frame": ee,
        "locked": dict(locks),
        "base": {"model": base_model} | {k: v for k, v in given.items() if v is not None},
    }
    if arm_root is not None:
        data["arm_root"] = arm_root
    if mount is not None:
        data["mount"] = _mount(mount)
    source = urdf.resolve()
    if not source.is_file():
        raise BadConfigError(f"{urdf}: no such URDF file")
    parsed = parse_urdf(source.read_text(errors="replace"), str(urdf))
    if find_wheels(parsed, None, str(urdf)) is None:
        missing = [
            f
            for f, v in (
                ("--wheel-radius", wheel_radius),
                ("--track-width", track_width),
                ("--mount", mount),
            )
            if v is None
        ]
        if missing:
            raise BadConfigError(
                f"{urdf}: no wheel joints in this URDF (an arm alone): give {', '.join(missing)}"
            )
    draft = robot_from_data(data, source)
    try:
        home = pick_home(draft)
    except ValueError as err:
        raise BadConfigError(f"{urdf}: cannot pick a home: {err}") from err
    robot = robot_from_data({**data, "home": home.tolist()}, source)
    given_base = [k for k, v in given.items() if v is not None] + (["mount"] if mount else [])
    text = render_robot_toml(
        robot, str(urdf.resolve()), locks, given_base, check_posture(robot, robot.home)
    )
    try:
        with made_parents(out, "--out"):
            write_atomic(out, text.encode())
    except OSError as err:
        raise BadConfigError(f"--out {out}: cannot write ({err.strerror})") from err
    _print_robot(robot)
    console.print(f"wrote {out}")


def _print_robot(robot: MobileManipulator) -> None:
    config = robot.config
    console.print(f"robot {config.name}: {robot.n_joints} arm joints to {config.ee_frame}")
    margins = limit_margins(robot, robot.home)
    for name, kind, lo, hi, v, q, margin in zip(
        robot.joint_names,
        robot.joints.kinds,
        robot.q_min,
        robot.q_max,
        robot.qd_max,
        robot.home,
        margins,
        strict=True,
    ):
        limits = "unbounded" if math.isinf(lo) else f"[{lo:.4g}, {hi:.4g}]"
        away = "" if math.isinf(margin) else f" ({margin:.1%} of its range from a limit)"
        console.print(
            f"  {name} {kind} {limits} |v| <= {v:.4g}, home {q:.4g}{away}", soft_wrap=True
        )
    if config.locked:
        locked = ", ".join(f"{n} = {v:.4g}" for n, v in config.locked)
        console.print(f"  locked: {locked}", soft_wrap=True)
    base = config.base
    console.print(
        f"base {base.model}: wheels {', '.join(robot.wheel_joint_names)}, radius "
        f"{base.wheel_radius_m:.4g} m, track {base.track_width_m:.4g} m, wheel speed <= "
        f"{base.wheel_speed_limit_rad_s:.4g} rad/s",
        soft_wrap=True,
    )
    xyz = ", ".join(f"{v:.4g}" for v in config.mount.xyz_m)
    rpy = ", ".join(f"{v:.4g}" for v in config.mount.rpy_rad)
    console.print(f"mount: xyz [{xyz}] m, rpy [{rpy}] rad", soft_wrap=True)


@robot_app.command("check")
def check(robot_toml: Annotated[Path, typer.Argument(help="Robot TOML to check.")]) -> None:
    """Print the chain, limits, wheels, mount and home; exit 1 with a line per problem."""
    robot = load_robot(robot_toml)
    _print_robot(robot)
    result = check_posture(robot, robot.home)
    T = result.T_base_ee
    finite = result.margins[np.isfinite(result.margins)]
    margin = f"{finite.min():.1%} of its range" if finite.size else "unbounded"
    console.print(
        f"home: nearest limit {margin}, manipulability {result.manipulability:.4g}, "
        f"end-effector {T[2, 3]:.3f} m above the ground, {T[0, 3]:.3f} m ahead",
        soft_wrap=True,
    )
    for problem in result.problems:
        err_console.print(
            f"error: {robot_toml}: {problem}", markup=False, highlight=False, soft_wrap=True
        )
    if result.problems:
        raise typer.Exit(1)

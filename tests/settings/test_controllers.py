"""Finding controllers by name: built-ins, module:Class, real entry points; each bad name."""

from __future__ import annotations

from pathlib import Path

import pytest

from coordtool.core.control import CONTROLLERS, DEFAULT_CONTROLLERS, RECORDED
from coordtool.errors import BadConfigError
from coordtool.settings.controllers import (
    ENTRY_POINT_GROUP,
    controller_name,
    parse_controller_list,
    resolve_controller,
    resolve_controllers,
)
from tests.support import plugin_controller
from tests.support.plugin_controller import StiffTracker

PLUGIN = "tests.support.plugin_controller"
FLAG = "--controllers"  # what names them, for messages


def write_distribution(root: Path, entry_points: dict[str, str]) -> Path:
    """A real installed distribution's metadata (what pip writes): importlib.metadata
    finds it on sys.path. Returns root, to go on sys.path or PYTHONPATH."""
    info = root / "coordtool_test_plugins-0.1.dist-info"
    info.mkdir(parents=True)
    (info / "METADATA").write_text(
        "Metadata-Version: 2.1\nName: coordtool-test-plugins\nVersion: 0.1\n"
    )
    lines = [f"[{ENTRY_POINT_GROUP}]", *(f"{k} = {v}" for k, v in entry_points.items())]
    (info / "entry_points.txt").write_text("\n".join(lines) + "\n")
    return root


def test_built_ins_resolve_to_their_classes():
    found = resolve_controllers(DEFAULT_CONTROLLERS, FLAG)
    assert [(c.name, c.cls) for c in found] == [(n, CONTROLLERS[n]) for n in DEFAULT_CONTROLLERS]


def test_module_class_is_imported_and_named_from_the_class():
    found = resolve_controller(f"{PLUGIN}:StiffTracker", FLAG)
    assert (found.name, found.cls) == ("stiff_tracker", StiffTracker)
    # a built-in named by its module:Class is the built-in
    builtin = next(iter(CONTROLLERS))
    cls = CONTROLLERS[builtin]
    assert resolve_controller(f"{cls.__module__}:{cls.__name__}", FLAG).name == builtin


@pytest.mark.parametrize(
    ("cls_name", "expected"),
    [("StiffTracker", "stiff_tracker"), ("PIDArm", "pid_arm"), ("Arm2D", "arm2_d"), ("x", "x")],
)
def test_controller_name_is_snake_case_of_the_class(cls_name: str, expected: str):
    assert controller_name(type(cls_name, (), {})) == expected
    assert controller_name(type(cls_name, (), {"name": "own"})) == "own"


def test_an_entry_point_of_an_installed_distribution(tmp_path: Path, monkeypatch):
    root = write_distribution(
        tmp_path, {"stiff": f"{PLUGIN}:StiffTracker", "broken": "no_such_module_x:Y"}
    )
    monkeypatch.syspath_prepend(str(root))
    found = resolve_controller("stiff", FLAG)
    assert (found.name, found.cls) == ("stiff", StiffTracker)
    with pytest.raises(BadConfigError) as err:
        resolve_controller("broken", FLAG)
    assert str(err.value).startswith("--controllers 'broken': entry point 'no_such_module_x:Y'")
    assert "ModuleNotFoundError" in str(err.value)


def test_without_the_distribution_the_entry_point_is_unknown():
    with pytest.raises(BadConfigError, match="'stiff': unknown controller; expected a built-in"):
        resolve_controller("stiff", FLAG)


class _Arity:
    reference = "r^d(t)"

    def __init__(self, robot: object, settings: object, initial: object, t0_s: float) -> None:
        pass

    def step(self, twist: object) -> None:
        pass

    def release_before(self, k: int) -> None:
        pass


class _NoReference(_Arity):
    reference = None  # type: ignore[assignment]

    def step(self, twist: object, meas: object, dt_s: float) -> None:
        pass


class _BadName(_NoReference):
    reference = "r^d(t)"
    name = "my-controller"


class _Recorded(_BadName):
    name = RECORDED


@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("nope", "unknown controller; expected a built-in"),
        ("no_such_module_x:Y", "cannot import module 'no_such_module_x' (ModuleNotFoundError"),
        (f"{PLUGIN}:Missing", f"module '{PLUGIN}' has no 'Missing'; expected a class"),
        (f"{PLUGIN}:", "expected module:Class"),
        (
            f"{PLUGIN}:NoStep",
            "not a controller (core/control/base.py Controller); expected a method step",
        ),
        (f"{PLUGIN}:StiffTracker.GAIN", "expected a class, not float"),
        (f"{__name__}:_Arity", "expected step taking 3 arguments besides self"),
        (f"{__name__}:_NoReference", "expected a class attribute reference (str"),
        (f"{__name__}:_BadName", "would be named 'my-controller'; expected letters, digits"),
        (f"{__name__}:_Recorded", f"would be named '{RECORDED}'"),
    ],
)
def test_each_bad_name_is_one_message_naming_it(text: str, expected: str):
    with pytest.raises(BadConfigError) as err:
        resolve_controller(text, "SWEEP.toml: controllers")
    message = str(err.value)
    assert message.startswith(f"SWEEP.toml: controllers {text!r}: ") and "\n" not in message
    assert expected in message, message


def test_a_list_names_each_controller_once():
    with pytest.raises(BadConfigError, match="a second controller named 'stiff_tracker'"):
        resolve_controllers([f"{PLUGIN}:StiffTracker", f"{PLUGIN}:StiffTracker"], FLAG)
    with pytest.raises(BadConfigError, match="no controller; expected at least one"):
        resolve_controllers([], FLAG)


def test_parse_controller_list():
    assert parse_controller_list(" traditional , mine:X", "--controllers") == (
        "traditional",
        "mine:X",
    )
    for bad in ("", "a,,b", " , "):
        with pytest.raises(BadConfigError, match=r"--controllers .*: expected comma-separated"):
            parse_controller_list(bad, "--controllers")


def test_the_plugin_module_is_outside_the_package():
    assert "coordtool" not in Path(plugin_controller.__file__).parts

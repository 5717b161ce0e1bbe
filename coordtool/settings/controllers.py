"""Controller names -> the classes that run them: a built-in, an entry point, module:Class.

This is the only place a controller is found outside core.control: looking up an entry
point reads the installed distributions' metadata and importing a module runs its code,
which the pure core does not do.
"""

from __future__ import annotations

import importlib
import inspect
import re
from collections.abc import Iterable
from importlib.metadata import EntryPoint, entry_points
from typing import cast

from coordtool.core.control import CONTROLLERS, RECORDED, Controller, NamedController
from coordtool.errors import BadConfigError

__all__ = [
    "ENTRY_POINT_GROUP",
    "controller_name",
    "parse_controller_list",
    "resolve_controller",
    "resolve_controllers",
]

ENTRY_POINT_GROUP = "coordtool.controllers"
"""The entry-point group an installed distribution names its controllers in."""

_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*")  # a ROS name token: topics and frames carry it
_EXPECTED = (
    f"a built-in ({', '.join(CONTROLLERS)}), an entry point of group {ENTRY_POINT_GROUP} "
    "or module:Class"
)
# what a step needs of a class, and the arguments the loop passes (besides self)
_METHODS = (("__init__", 4), ("step", 3), ("release_before", 1))


def parse_controller_list(text: str, where: str) -> tuple[str, ...]:
    """``traditional,perceptive,pkg.mod:Mine`` as names, in order (spaces around ignored).

    Raises:
        BadConfigError: an empty list or an empty name, naming ``where`` (e.g. the flag).
    """
    names = tuple(part.strip() for part in text.split(","))
    if not text.strip() or not all(names):
        raise BadConfigError(f"{where} {text!r}: expected comma-separated names, {_EXPECTED}")
    return names


def controller_name(cls: type) -> str:
    """The name a module:Class controller's results carry: its own ``name`` attribute if
    the class sets one, else its class name in snake_case (``SlowArm`` -> ``slow_arm``)."""
    own = vars(cls).get("name")
    if isinstance(own, str):
        return own
    return re.sub(r"(?<=[a-z0-9])(?=[A-Z])|(?<=[A-Z])(?=[A-Z][a-z])", "_", cls.__name__).lower()


def _entry_point(text: str) -> EntryPoint | None:
    found = [ep for ep in entry_points(group=ENTRY_POINT_GROUP) if ep.name == text]
    return found[0] if found else None


def _import_class(text: str, where: str) -> object:
    module_name, _, attr = text.partition(":")
    if not module_name or not attr:
        raise BadConfigError(f"{where} {text!r}: expected module:Class, e.g. mypkg.control:Mine")
    try:
        target: object = importlib.import_module(module_name)
    except Exception as err:  # the plug-in's own code runs here: any error is its
        raise BadConfigError(
            f"{where} {text!r}: cannot import module {module_name!r} "
            f"({type(err).__name__}: {err}); expected it importable from this environment"
        ) from err
    for part in attr.split("."):
        if not hasattr(target, part):
            raise BadConfigError(
                f"{where} {text!r}: module {module_name!r} has no {attr!r}; expected a class"
            )
        target = getattr(target, part)
    return target


def _load_entry_point(ep: EntryPoint, text: str, where: str) -> object:
    try:
        return ep.load()
    except Exception as err:  # the plug-in's own code runs here: any error is its
        raise BadConfigError(
            f"{where} {text!r}: entry point {ep.value!r} of group {ENTRY_POINT_GROUP} "
            f"cannot be loaded ({type(err).__name__}: {err})"
        ) from err


def _protocol_gap(target: object) -> str | None:
    """What ``target`` lacks of the Controller protocol, None when it has all of it."""
    if not inspect.isclass(target):
        return f"a class, not {type(target).__name__}"
    if not isinstance(getattr(target, "reference", None), str):
        return "a class attribute reference (str, e.g. 'r^d(t)': what its errors are against)"
    for method, count in _METHODS:
        fn = getattr(target, method, None)
        if not callable(fn):
            return f"a method {method}"
        try:
            inspect.signature(fn).bind(None, *range(count))
        except TypeError:
            return f"{method} taking {count} arguments besides self"
        except ValueError:  # no signature to read (a builtin): trust it
            continue
    return None


def resolve_controller(text: str, where: str) -> NamedController:
    """The controller a name stands for, checked against the Controller protocol.

    A name is, in this order: a built-in (core.control.CONTROLLERS), the name of an
    entry point of group ENTRY_POINT_GROUP among the installed distributions, or
    ``module:Class`` importable from the current environment (PYTHONPATH included).

    Args:
        text: the name as given.
        where: what gave it, for messages (a flag, or a file and key).

    Raises:
        BadConfigError: one line naming ``where``, the name and what was expected.
    """
    if text in CONTROLLERS:
        return NamedController(text, CONTROLLERS[text])
    if ":" in text:
        target = _import_class(text, where)
        name = controller_name(target) if inspect.isclass(target) else text
    else:
        ep = _entry_point(text)
        if ep is None:
            raise BadConfigError(f"{where} {text!r}: unknown controller; expected {_EXPECTED}")
        target, name = _load_entry_point(ep, text, where), text
    gap = _protocol_gap(target)
    if gap is not None:
        raise BadConfigError(
            f"{where} {text!r}: not a controller (core/control/base.py Controller); expected {gap}"
        )
    if CONTROLLERS.get(name) is target:  # a built-in named by its module:Class
        return NamedController(name, CONTROLLERS[name])
    if not _NAME.fullmatch(name) or name == RECORDED or name in CONTROLLERS:
        raise BadConfigError(
            f"{where} {text!r}: its results would be named {name!r}; expected letters, digits "
            f"and _, starting with a letter, other than {RECORDED} and the built-ins"
        )
    return NamedController(name, cast("type[Controller]", target))


def resolve_controllers(texts: Iterable[str], where: str) -> tuple[NamedController, ...]:
    """Every named controller (resolve_controller), at least one, no name twice.

    Raises:
        BadConfigError: one line naming ``where`` and the name at fault.
    """
    out: list[NamedController] = []
    for text in texts:
        named = resolve_controller(text, where)
        if any(n.name == named.name for n in out):
            raise BadConfigError(
                f"{where} {text!r}: a second controller named {named.name!r}; "
                "expected each controller once"
            )
        out.append(named)
    if not out:
        raise BadConfigError(f"{where}: no controller; expected at least one, {_EXPECTED}")
    return tuple(out)

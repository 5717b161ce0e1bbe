"""The package's layers: imports run downward only, with no cycle, and the core stays pure."""

from __future__ import annotations

import ast
import re
import sys
from collections import defaultdict
from pathlib import Path

PACKAGE = Path(__file__).parents[1] / "coordtool"

# Lowest first; a package may import its own layer's and lower layers' packages only.
LAYERS = (
    ("errors", "atomic", "kernels"),
    ("core",),
    ("settings", "logs"),
    ("results", "scenarios"),
    ("replay",),
    ("live", "report"),
    ("sweep",),
    ("app",),
    ("bench",),
)
LAYER_OF = {pkg: i for i, layer in enumerate(LAYERS) for pkg in layer}
# What core may import besides itself, the kernels and errors: no file I/O, TOML, tables,
# CLI (pathlib only for the type of settings that name a file).
CORE_THIRD_PARTY = {"numpy", "pinocchio"}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports() -> dict[str, set[str]]:
    """Every module's imports (absolute names, modules rather than their members)."""
    modules = {_module_name(p): p for p in PACKAGE.rglob("*.py")}
    edges: dict[str, set[str]] = defaultdict(set)
    for name, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                for alias in node.names:
                    full = f"{node.module}.{alias.name}"
                    edges[name].add(full if full in modules else node.module)
            elif isinstance(node, ast.Import):
                edges[name].update(alias.name for alias in node.names)
    return edges


def _package(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else ""


def test_every_package_has_a_layer():
    packages = {p.stem if p.is_file() else p.name for p in PACKAGE.iterdir()}
    packages -= {"__init__", "__pycache__", "robots"}
    assert packages <= set(LAYER_OF), sorted(packages - set(LAYER_OF))


def test_imports_run_downward():
    upward = [
        f"{src} -> {dst}"
        for src, dsts in _imports().items()
        for dst in dsts
        if dst.startswith("coordtool.")
        and _package(src) in LAYER_OF
        and LAYER_OF[_package(dst)] > LAYER_OF[_package(src)]
    ]
    assert not upward


def test_no_import_cycle_between_modules():
    edges = {
        src: {d for d in dsts if d.startswith("coordtool.")} for src, dsts in _imports().items()
    }
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(node: str, stack: list[str]) -> bool:
        state[node] = 1
        for nxt in edges.get(node, ()):
            if state.get(nxt) == 1:
                cycle.extend([*stack[stack.index(nxt) :], nxt] if nxt in stack else [node, nxt])
                return True
            if nxt not in state and visit(nxt, [*stack, nxt]):
                return True
        state[node] = 2
        return False

    for module in sorted(edges):
        if module not in state and visit(module, [module]):
            break
    assert not cycle, " -> ".join(cycle)


def test_core_imports_only_core_kernels_errors_and_math():
    allowed_std = set(sys.stdlib_module_names) - {
        "tomllib", "io", "os", "shutil", "tempfile", "subprocess", "socket",
    }  # fmt: skip
    bad = []
    for src, dsts in _imports().items():
        if _package(src) != "core":
            continue
        for dst in dsts:
            top = dst.split(".")[0]
            if top == "coordtool":
                ok = _package(dst) in {"core", "kernels", "errors"}
            else:
                ok = top in CORE_THIRD_PARTY or top in allowed_std or top == "__future__"
            if not ok:
                bad.append(f"{src} -> {dst}")
    assert not bad


def test_core_names_no_command_line_flag():
    """Flags are the app's: core's errors name settings, the app names the flag."""
    flag = re.compile(r"(^|[\s'\"(])--[a-z]")
    found = []
    for path in (PACKAGE / "core").rglob("*.py"):
        tree = ast.parse(path.read_text())
        docstrings = {
            id(owner.body[0].value)
            for owner in ast.walk(tree)
            if isinstance(owner, ast.Module | ast.ClassDef | ast.FunctionDef)
            and owner.body
            and isinstance(owner.body[0], ast.Expr)
        }
        found += [
            f"{path.name}:{node.lineno}: {node.value[:40]!r}"
            for node in ast.walk(tree)
            if isinstance(node, ast.Constant)
            and isinstance(node.value, str)
            and id(node) not in docstrings
            and flag.search(node.value)
        ]
    assert not found


# Each compiled kernel module and the one package whose wrappers reach it (docs/architecture.md).
KERNEL_OWNERS = {
    "arm": "core",
    "control": "core",
    "hand": "core",
    "laws": "core",
    "loop": "core",
    "path": "core",
    "plan": "core",
    "plant": "core",
    "polyline": "core",
    "rows": "core",
    "tracking": "core",
    "chunk": "logs",
    "published": "logs",
    "run_steps": "logs",
    "transforms": "logs",
}


def test_every_kernel_has_one_owner():
    kernels = {p.stem for p in (PACKAGE / "kernels").glob("*.pyx")}
    assert kernels == set(KERNEL_OWNERS)


def test_the_kernels_are_reached_only_by_their_owner():
    """A kernel module is imported only by its owner package's wrappers, nor by the tests."""
    outside = sorted(
        f"{src} -> {dst}"
        for src, dsts in _imports().items()
        for dst in dsts
        if dst.startswith("coordtool.kernels")
        and _package(src) not in {"kernels", KERNEL_OWNERS.get(_kernel(dst))}
    )
    assert not outside
    tests = Path(__file__).parent
    importing = sorted(
        str(path.relative_to(tests))
        for path in tests.rglob("*.py")
        for node in ast.walk(ast.parse(path.read_text()))
        if (
            isinstance(node, ast.ImportFrom) and (node.module or "").startswith("coordtool.kernels")
        )
        or (
            isinstance(node, ast.Import)
            and any(a.name.startswith("coordtool.kernels") for a in node.names)
        )
    )
    assert not importing


def _kernel(module: str) -> str:
    """The kernel module of an imported name: coordtool.kernels.<kernel>[.<member>]."""
    parts = module.split(".")
    return parts[2] if len(parts) > 2 else ""

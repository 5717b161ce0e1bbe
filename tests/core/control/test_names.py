"""Controllers named in one place: no name literal outside core/control; titles, colours."""

from __future__ import annotations

import ast
from pathlib import Path

from coordtool.core.control import (
    BASELINE,
    CONTROLLERS,
    DEFAULT_CONTROLLERS,
    PALETTE,
    RECORDED,
    colours,
    compared,
    display_order,
    title_of,
)

PACKAGE = Path(__file__).parents[3] / "coordtool"
CONTROL = PACKAGE / "core" / "control"


def _names_a_controller(text: str, names: set[str]) -> bool:
    """The text is a controller's name, or a topic naming one ("/perceptive/odom")."""
    return text in names or (text.startswith("/") and bool(names & set(text.split("/")[1:-1])))


def _name_literals(path: Path, root: Path, names: set[str]) -> list[str]:
    """'file:line "text"' for every string constant of the file that names a controller."""
    return [
        f"{path.relative_to(root)}:{node.lineno} {node.value!r}"
        for node in ast.walk(ast.parse(path.read_text(), str(path)))
        if isinstance(node, ast.Constant)
        and isinstance(node.value, str)
        and _names_a_controller(node.value, names)
    ]


def test_no_controller_name_literal_outside_core_control():
    names = {*CONTROLLERS, RECORDED}
    modules = [p for p in PACKAGE.rglob("*.py") if CONTROL not in p.parents]
    assert len(modules) > 100
    found = [hit for p in modules for hit in _name_literals(p, PACKAGE.parent, names)]
    assert found == [], "name controllers by core.control's constants (BASELINE, ...)"


def test_the_scan_finds_a_literal_and_passes_prose(tmp_path: Path):
    path = tmp_path / "mod.py"
    topic = f"/{BASELINE}/odom"
    path.write_text(
        f'"""About the {RECORDED} run."""\nX = {BASELINE!r}\nY = f"{{X}} {BASELINE}"\n'
        f'Z = ("/{BASELINE}x/odom", {topic!r}, "a/{BASELINE}/b")\n'
    )
    found = _name_literals(path, tmp_path, {BASELINE, RECORDED})
    assert found == [f"mod.py:2 {BASELINE!r}", f"mod.py:4 {topic!r}"]


def test_defaults_and_baseline_are_built_ins():
    assert set(DEFAULT_CONTROLLERS) <= set(CONTROLLERS) and len(DEFAULT_CONTROLLERS) == 2
    assert BASELINE in DEFAULT_CONTROLLERS and RECORDED not in CONTROLLERS


def test_titles_of_known_and_plug_in_names():
    titles = {title_of(n) for n in (*CONTROLLERS, RECORDED)}
    assert len(titles) == len(CONTROLLERS) + 1  # each known one has its own
    assert title_of("my_damped_arm") == "My damped arm"
    assert title_of("SlowArm") == "SlowArm"
    assert title_of("_") == "_"


def test_colours_fixed_for_known_names_cycled_for_the_others():
    many = [f"plugin_{i}" for i in range(len(PALETTE) + 2)]
    alone = colours([BASELINE])
    mixed = colours([*many[:3], BASELINE, RECORDED, *many[3:]])
    assert mixed[BASELINE] == alone[BASELINE] and mixed[RECORDED] != mixed[BASELINE]
    assert [mixed[n] for n in many] == [PALETTE[i % len(PALETTE)] for i in range(len(many))]
    assert mixed[BASELINE] not in PALETTE and mixed[RECORDED] not in PALETTE
    assert len(set(mixed.values())) == len(PALETTE) + 2  # distinct until the palette cycles


def test_compared_against_the_baseline():
    others = [n for n in CONTROLLERS if n != BASELINE]
    assert compared([BASELINE, *others, RECORDED, "mine"]) == (*others, "mine")
    assert compared([*others, "mine"]) == ()  # no baseline: nothing to compare against


def test_display_order_built_ins_first_plug_ins_as_named_recorded_last():
    names = [RECORDED, "zeta", *reversed(list(CONTROLLERS)), "alpha", "zeta"]
    assert display_order(names) == (*CONTROLLERS, "zeta", "alpha", RECORDED)

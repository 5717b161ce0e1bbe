"""One number rule and one [initial] table for every TOML file coordtool reads."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from coordtool.errors import BadConfigError
from coordtool.live.settings import load_record_settings
from coordtool.scenarios import load_scenario
from coordtool.settings.tables import (
    InitialTable,
    initial_table,
    integer,
    number,
    number_list,
    table_number,
)
from coordtool.sweep.parse import load_plan

NOT_NUMBERS = [True, "1.0", math.inf, -math.inf, math.nan, [1.0], None]


@pytest.mark.parametrize("value", [0, 3, -2.5, 1e300])
def test_a_finite_integer_or_float_is_a_number(value) -> None:
    got = number(value, "f.toml x")
    assert isinstance(got, float) and got == value


@pytest.mark.parametrize("value", NOT_NUMBERS)
def test_anything_else_is_refused_with_one_message(value) -> None:
    with pytest.raises(BadConfigError, match=r"^f\.toml x = .*: expected a number$"):
        number(value, "f.toml x")


def test_a_table_number_names_its_key_and_takes_the_default() -> None:
    assert table_number({}, "rate_hz", 100, "f.toml") == 100.0
    with pytest.raises(BadConfigError, match=r"^f\.toml rate_hz = 'fast': expected a number$"):
        table_number({"rate_hz": "fast"}, "rate_hz", 100, "f.toml")


@pytest.mark.parametrize("value", [-1, 1.0, True, "3"])
def test_an_integer_is_whole_and_not_negative(value) -> None:
    assert integer(7, "f.toml seed") == 7
    with pytest.raises(BadConfigError, match=r"f\.toml seed = .*: expected a non-negative integer"):
        integer(value, "f.toml seed")


def test_number_lists_follow_the_rule() -> None:
    assert number_list([1, 2.5], 2, "w") == (1.0, 2.5)
    for bad in ([1, math.inf], [1, True], [1], "1, 2"):
        with pytest.raises(BadConfigError, match="expected a list of 2 numbers"):
            number_list(bad, 2, "w")


def test_the_initial_table() -> None:
    assert initial_table({}, "f.toml") == InitialTable()
    got = initial_table({"initial": {"base": [1, 2, 0.5], "q": [0.1, 0.2]}}, "f.toml")
    assert got == InitialTable((1.0, 2.0, 0.5), (0.1, 0.2))
    with pytest.raises(BadConfigError, match=r"f\.toml \[initial\]: expected keys"):
        initial_table({"initial": {"pose": [0, 0, 0]}}, "f.toml")
    with pytest.raises(BadConfigError, match=r"f\.toml \[initial\] base = .*3 numbers"):
        initial_table({"initial": {"base": [0, 0]}}, "f.toml")
    # beyond any robot's pose: refused at the edge
    assert initial_table({"initial": {"base": [1e8, -1e8, 0]}}, "f").base == (1e8, -1e8, 0)
    with pytest.raises(
        BadConfigError, match=r"f\.toml \[initial\] base = .*1e\+300 is beyond 1e\+08"
    ):
        initial_table({"initial": {"base": [1e300, 0, 0]}}, "f.toml")
    with pytest.raises(BadConfigError, match=r"f\.toml \[initial\] q = .*-2e\+09 is beyond"):
        initial_table({"initial": {"q": [0.1, -2e9]}}, "f.toml")


def _write(tmp_path: Path, name: str, text: str) -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize("bad", ["inf", "true", '"2"'])
def test_scenario_record_and_sweep_files_share_the_rule(tmp_path: Path, bad: str) -> None:
    scenario = _write(tmp_path, "s.toml", f'rate_hz = {bad}\n[commands]\nkind = "constant"\n')
    with pytest.raises(BadConfigError, match=r"s\.toml rate_hz = .*: expected a number$"):
        load_scenario(scenario)
    record = _write(tmp_path, "r.toml", f"rate_hz = {bad}\n")
    with pytest.raises(BadConfigError, match=r"r\.toml rate_hz = .*: expected a number$"):
        load_record_settings(record)
    plan = _write(tmp_path, "p.toml", f'scenario = "straight-line"\n[fixed]\nk_b = {bad}\n')
    with pytest.raises(BadConfigError, match=r"p\.toml \[fixed\] k_b = .*: expected a number$"):
        load_plan(plan)

"""Joint maps: parsed from flags, suggested when names differ by a pattern."""

from __future__ import annotations

import pytest

from coordtool.errors import BadConfigError
from coordtool.logs.jointnames import describe_map, parse_joint_map, suggest_joint_map

ARM = [f"arm_joint_{i}" for i in range(1, 8)]
WHEELS = ["left_wheel_joint", "right_wheel_joint"]


def test_a_common_prefix_is_found():
    seen = ["robot1/" + n for n in ARM + WHEELS] + ["robot1/gripper"]
    found = suggest_joint_map(ARM + WHEELS, seen)
    assert found == {"robot1/" + n: n for n in ARM + WHEELS}


def test_a_suffix_is_found():
    seen = [n + "_rev" for n in ARM]
    assert suggest_joint_map(ARM, seen) == {n + "_rev": n for n in ARM}


def test_the_same_words_in_another_order_are_found():
    seen = [f"arm_{i}_joint" for i in range(1, 8)] + ["wheel_left_joint", "wheel_right_joint"]
    found = suggest_joint_map(ARM + WHEELS, [*seen, "head_1_joint"])
    assert found is not None and found["arm_3_joint"] == "arm_joint_3"
    assert found["wheel_right_joint"] == "right_wheel_joint"


def test_numbering_from_zero_is_found():
    seen = [f"joint{i}" for i in range(7)]
    wanted = [f"joint_{i}" for i in range(1, 8)]
    assert suggest_joint_map(wanted, seen) == {f"joint{i}": f"joint_{i + 1}" for i in range(7)}


def test_no_pattern_no_suggestion():
    assert suggest_joint_map(ARM, ["shoulder", "elbow", "wrist"]) is None
    assert suggest_joint_map(ARM, ARM) is None  # nothing is missing


def test_parse_and_describe():
    pairs = parse_joint_map(["a=arm_joint_1", " b = arm_joint_2 "])
    assert pairs == (("a", "arm_joint_1"), ("b", "arm_joint_2"))
    assert describe_map(dict(pairs)) == "--joint-map a=arm_joint_1 --joint-map b=arm_joint_2"


@pytest.mark.parametrize("item", ["a", "=b", "a="])
def test_a_bad_item_is_one_line(item):
    with pytest.raises(BadConfigError, match=rf"--joint-map '{item}': expected LOG_NAME=URDF_NAME"):
        parse_joint_map([item])


def test_one_log_name_twice_is_refused():
    with pytest.raises(BadConfigError, match="a is already mapped to x"):
        parse_joint_map(["a=x", "a=y"])

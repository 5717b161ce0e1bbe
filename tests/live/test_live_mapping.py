"""Axes to twist as spacenav_node does it, idle zeroing, buttons, and the record TOML."""

from __future__ import annotations

import numpy as np
import pytest

from coordtool.errors import BadConfigError
from coordtool.live.buttons import BlockButtons, ButtonSettings
from coordtool.live.display import status_line
from coordtool.live.mapping import AxisMapper, SpacenavMapping
from coordtool.live.protocol import ButtonEvent, MotionEvent
from coordtool.live.recording import ControllerStatus, LiveStatus
from coordtool.live.settings import load_record_settings
from coordtool.logs import JoyScale


def test_axis_order_and_scale_follow_spacenav_node() -> None:
    mapping = SpacenavMapping(linear_scale=(1.0, 2.0, 3.0), angular_scale=(4.0, 5.0, 6.0))
    mapper = AxisMapper(mapping)
    mapper.motion(MotionEvent(x=64, y=128, z=256, rx=-32, ry=16, rz=512, period_ms=8), 0.0)
    axes = mapper.axes(0.0)
    # lin = (z, -x, y) / 512, ang = (rz, -rx, ry) / 512
    np.testing.assert_allclose(axes, [0.5, -0.125, 0.25, 1.0, 0.0625, 0.03125])
    np.testing.assert_allclose(mapper.twist(axes), [0.5, -0.25, 0.75, 4.0, 0.3125, 0.1875])


def test_default_scales_match_replays_joy_scale() -> None:
    scale = SpacenavMapping().scale
    assert np.all(scale[:3] == JoyScale().linear_mps)
    assert np.all(scale[3:] == JoyScale().angular_rad_s)


def test_idle_device_gives_zero_after_the_timeout() -> None:
    mapper = AxisMapper(SpacenavMapping(static_timeout_s=0.1))
    mapper.motion(MotionEvent(0, 0, 512, 0, 0, 0, 10), 1.0)
    assert mapper.axes(1.1)[0] == 1.0
    assert np.all(mapper.axes(1.1001) == 0.0)


def test_deadband_when_not_zeroing_when_static() -> None:
    mapping = SpacenavMapping(
        zero_when_static=False, static_trans_deadband=0.1, static_rot_deadband=0.1
    )
    mapper = AxisMapper(mapping)
    mapper.motion(MotionEvent(x=-25, y=0, z=40, rx=0, ry=300, rz=0, period_ms=10), 0.0)
    idle = mapper.axes(1.0)
    # translation all below 0.1 of full scale: zeroed; rotation has 300/512: kept
    np.testing.assert_allclose(idle, [0, 0, 0, 0, 0, 300 / 512])


def test_toggle_and_hold_buttons() -> None:
    toggle = BlockButtons(ButtonSettings())
    toggle.button(ButtonEvent(0, True))
    toggle.button(ButtonEvent(0, False))
    assert toggle.blocked_base and not toggle.blocked_arm
    toggle.button(ButtonEvent(1, True))
    assert toggle.blocked_arm and toggle.pressed == [0, 1]
    toggle.button(ButtonEvent(0, True))
    assert not toggle.blocked_base
    hold = BlockButtons(ButtonSettings(mode="hold"))
    hold.button(ButtonEvent(1, True))
    assert hold.blocked_arm
    hold.button(ButtonEvent(1, False))
    assert not hold.blocked_arm
    hold.button(ButtonEvent(5, True))
    assert hold.pressed == [0, 0, 0, 0, 0, 1]


def test_record_toml(tmp_path) -> None:
    path = tmp_path / "rec.toml"
    path.write_text(
        'rate_hz = 50\ncontrollers = "both"\n'
        "[spacenav]\nfull_scale = 350\nlinear_scale = [0.2, 0.2, 0.1]\n"
        'zero_when_static = false\n[buttons]\nblock_base = 1\nblock_arm = 0\nmode = "hold"\n'
        "[initial]\nbase = [1.0, 2.0, 0.5]\n[plant]\ntau_base_s = 0.8\n[controller]\nk_b = 2.0\n"
    )
    s = load_record_settings(path)
    assert s.rate_hz == 50 and [c.name for c in s.controllers] == ["traditional", "perceptive"]
    assert s.spacenav.full_scale == 350 and s.spacenav.linear_scale == (0.2, 0.2, 0.1)
    assert not s.spacenav.zero_when_static
    assert (s.buttons.block_base, s.buttons.block_arm, s.buttons.mode) == (1, 0, "hold")
    assert s.initial_base == (1.0, 2.0, 0.5)
    assert s.plant.tau_base_s == 0.8 and s.control.k_b == 2.0


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("speed = 1\n", "unknown key 'speed'"),
        ("[spacenav]\nfull_scale = 0\n", "full_scale"),
        ("[spacenav]\nlinear_scale = [1, 2]\n", "linear_scale"),
        ('controllers = "fancy"\n', "controllers 'fancy': unknown"),
        ("[buttons]\nblock_base = 1\nblock_arm = 1\n", "both 1"),
        ('[buttons]\nmode = "tap"\n', "buttons.mode"),
        ("rate_hz = 0\n", "rate_hz"),
    ],
)
def test_bad_record_toml_names_the_key(tmp_path, text: str, match: str) -> None:
    path = tmp_path / "bad.toml"
    path.write_text(text)
    with pytest.raises(BadConfigError, match=match):
        load_record_settings(path)


def test_status_line_shows_error_s_star_and_blocking() -> None:
    status = LiveStatus(
        t_s=12.345,
        twist=np.zeros(6),
        blocked_base=True,
        blocked_arm=False,
        controllers=(
            ControllerStatus("traditional", 0.0123, float("nan")),
            ControllerStatus("perceptive", 0.0042, 0.5),
        ),
        overruns=0,
        daemon_lost=False,
    )
    line = status_line(status)
    assert line == (
        "t 12.35 s  traditional e 12.3 mm  perceptive e 4.2 mm s* 0.500 m  base blocked"
    )
    assert len(line) < 80

"""Reading robot, scenario and sweep TOML into the core's settings dataclasses."""

from coordtool.settings.robot import DEFAULT_ROBOT_TOML, load_robot, load_robot_config
from coordtool.settings.tables import number_list, read_toml, settings_from_table

__all__ = [
    "DEFAULT_ROBOT_TOML",
    "load_robot",
    "load_robot_config",
    "number_list",
    "read_toml",
    "settings_from_table",
]

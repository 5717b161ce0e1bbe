"""Scenarios: operator command streams and event schedules (built-in TOML files or a user's)."""

from coordtool.scenarios.generators import ConstantCommands, SpaceballCommands, generate
from coordtool.scenarios.loader import BUILTIN_SCENARIOS, Scenario, build_inputs, load_scenario

__all__ = [
    "BUILTIN_SCENARIOS",
    "ConstantCommands",
    "Scenario",
    "SpaceballCommands",
    "build_inputs",
    "generate",
    "load_scenario",
]

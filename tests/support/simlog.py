"""Simulated runs with known plant settings, written by coordtool simulate's library call."""

from __future__ import annotations

from pathlib import Path

from coordtool.app.jobs import SimulateOptions, simulate_to_dir
from coordtool.results.stream import RunSummary

PLANT = {"tau_base_s": 0.7, "turning_efficiency": 0.85, "tau_arm_s": 0.03}
BLOCK = (2.0, 3.0)


def scenario_toml(folder: Path, duration_s: float = 5.0) -> Path:
    """The straight-line task (the base must turn) on a plant of PLANT, blocked over BLOCK."""
    path = folder / "known-plant.toml"
    plant = "\n".join(f"{k} = {v}" for k, v in PLANT.items())
    path.write_text(
        f'name = "known-plant"\nduration_s = {duration_s}\nseed = 3\n'
        '[commands]\nkind = "constant"\ntwist = [0.0, 0.08, 0.0, 0.0, 0.0, 0.05]\n'
        f"[plant]\n{plant}\n"
        f'[[events]]\ntarget = "base"\nstart = {BLOCK[0]}\nend = {BLOCK[1]}\n'
    )
    return path


def simulate_known_plant(folder: Path, duration_s: float = 5.0) -> tuple[Path, RunSummary]:
    """(result directory, result) of a run on the known plant."""
    out = folder / "run"
    result = simulate_to_dir(SimulateOptions(scenario=str(scenario_toml(folder, duration_s))), out)
    return out, result

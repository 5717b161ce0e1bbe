"""The command line's flags for choices the lower layers name by their options' fields."""

from __future__ import annotations

from coordtool.logs.topics import Role

__all__ = [
    "CLUSTER_FLAGS",
    "OPTION_FLAGS",
    "REPLAY_FLAGS",
    "ROLE_FLAGS",
    "RUN_SIZE_FLAGS",
    "SCENARIO_FLAG",
    "SWEEP_FLAGS",
]

ROLE_FLAGS: tuple[tuple[Role, str], ...] = (
    (Role.COMMANDS, "--twist-topic"),
    (Role.JOINTS, "--joints-topic"),
    (Role.WHEELS, "--wheels-topic"),
    (Role.BASE, "--odom-topic"),
)
"""The flag that chooses each role's topic (logs.ReadOptions.labels), for info and replay:
the log readers' messages name it where a library caller sees the field (joints_topic)."""

OPTION_FLAGS: tuple[tuple[str, str], ...] = (
    ("time_source", "--time"),
    ("base_from", "--base-from"),
    ("base_frame", "--base-frame"),
)
"""The flag of each ReadOptions field the log readers name in messages
(logs.ReadOptions.option_labels): "chosen with --time log", "--base-from wheels"."""

REPLAY_FLAGS: tuple[tuple[str, str], ...] = (
    ("command_frame", "--command-frame"),
    ("odom_topic", dict(ROLE_FLAGS)[Role.BASE]),
    ("base_frame", dict(OPTION_FLAGS)["base_frame"]),
)
"""The flags replay's messages name (replay.ReplaySettings.labels): the frame of the logged
twists, the base's topic and its frame."""

SCENARIO_FLAG = "--scenario"
"""The flag naming simulate's scenario (scenarios.load_scenario's label)."""

RUN_SIZE_FLAGS = "--duration/--rate"
"""The flags overriding a scenario's duration_s and rate_hz (build_inputs' overrides_label)."""

SWEEP_FLAGS: tuple[tuple[str, str], ...] = (
    ("out_dir", "--out"),
    ("resume", "--resume"),
    ("max_runs", "--max-runs"),
)
"""The flags sweep's messages name (sweep.SweepOptions.labels): "--out DIR: already holds
sweep.parquet; pass --resume to continue", "raise the limit with --max-runs"."""

CLUSTER_FLAGS: tuple[tuple[str, str], ...] = (
    ("workers", "--workers"),
    ("scheduler", "--scheduler"),
)
"""The flags choosing sweep's cluster (sweep.ClusterOptions.labels)."""

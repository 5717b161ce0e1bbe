"""bench.memory.replay_pair: both replays run as their own processes, side by side."""

from __future__ import annotations

from pathlib import Path

from coordtool.bench.memory import cli_process, replay_pair


def test_replay_pair_gives_both_runs_and_their_ratios(tmp_path: Path) -> None:
    for key, duration in (("short", "1"), ("long", "2")):
        cli_process("simulate", "--duration", duration, "--out", str(tmp_path / key))
    pair = replay_pair(tmp_path, 1.0, 2.0)
    short, long = pair["short"], pair["long"]
    assert isinstance(short, dict) and isinstance(long, dict)
    assert short["session_s"] == 1.0 and long["session_s"] == 2.0
    assert short["peak_rss_mib"] > 0 and long["wall_s"] > 0
    assert pair["long_over_short"] == long["wall_s"] / short["wall_s"]
    assert (tmp_path / "replay-long" / "metrics.json").is_file()

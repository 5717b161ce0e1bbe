"""A live recording replays: `coordtool replay` reruns it and reproduces the live run."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from coordtool.live import RecordOptions, record_to_mcap
from coordtool.live.display import block_text
from coordtool.live.protocol import ButtonEvent, MotionEvent
from coordtool.results.timeseries_writer import timeseries_frame
from tests.live.fake_spacenavd import FakeSpacenavd, LockstepClock, Scripted
from tests.support.cli import run_cli

pytestmark = pytest.mark.slow  # a real-time recording, replayed

PUSH = MotionEvent(x=-150, y=40, z=400, rx=30, ry=-60, rz=250, period_ms=8)
TURN = MotionEvent(x=200, y=-80, z=100, rx=-50, ry=120, rz=-300, period_ms=8)


def test_replay_of_a_recording_reproduces_the_live_run(sock_dir) -> None:
    script = [
        *(Scripted(0.005 + 0.02 * i, PUSH) for i in range(40)),
        *(Scripted(0.805 + 0.02 * i, TURN) for i in range(30)),
        Scripted(0.405, ButtonEvent(0, True)),  # base blocked 0.41-0.91 s (toggled)
        Scripted(0.455, ButtonEvent(0, False)),
        Scripted(0.905, ButtonEvent(0, True)),
        Scripted(0.955, ButtonEvent(0, False)),
        Scripted(1.105, ButtonEvent(1, True)),  # arm blocked 1.11-1.31 s
        Scripted(1.155, ButtonEvent(1, False)),
        Scripted(1.305, ButtonEvent(1, True)),
        Scripted(1.355, ButtonEvent(1, False)),
    ]
    d = FakeSpacenavd(sock_dir / "s.sock", script, die=False)
    out = sock_dir / "live.mcap"
    try:
        rec = record_to_mcap(
            RecordOptions(socket=d.path, duration_s=2.0, controller="both"),
            out,
            clock=LockstepClock(d),
        )
    finally:
        d.close()
    blocks = [f"--block={block_text(e)}" for e in rec.blocks()]
    assert blocks == ["--block=base:0.405-0.905", "--block=arm:1.105-1.305"]
    res = run_cli("replay", str(out), *blocks, "--out", str(sock_dir / "replay"))
    assert res.returncode == 0, res.stderr
    ts = pd.read_parquet(sock_dir / "replay" / "timeseries.parquet")
    cols = ["base_x", "base_y", "base_theta", *(f"q_{i}" for i in range(1, 8)), "x", "y", "yaw"]
    for trace in rec.traces:
        live = timeseries_frame([trace])
        again = ts[ts["controller"] == trace.controller].head(rec.steps)
        assert len(again) == rec.steps
        np.testing.assert_allclose(again["t"], live["t"], atol=1e-9)
        assert (again["blocked_base"].to_numpy() == live["blocked_base"].to_numpy()).all()
        assert (again["blocked_arm"].to_numpy() == live["blocked_arm"].to_numpy()).all()
        np.testing.assert_allclose(again[cols].to_numpy(), live[cols].to_numpy(), atol=1e-9)
    recorded = ts[ts["controller"] == "recorded"]
    assert len(recorded) == rec.steps  # the perceptive run, as measured, beside the reruns

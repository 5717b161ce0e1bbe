"""The sweep's row store: part files written atomically, a killed sweep's removed at open."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

from coordtool import atomic
from coordtool.bench.sweep import bench_specs
from coordtool.sweep.rows import failed_row
from coordtool.sweep.store import PARTS_DIR, SweepStore, read_sweep_table


def test_a_killed_sweeps_parts_go_at_open_and_each_part_needs_no_scan(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    dead = subprocess.Popen(["true"])
    dead.wait()
    parts = tmp_path / "out" / PARTS_DIR
    parts.mkdir(parents=True)
    stale = parts / f".part-000047.parquet.{dead.pid}.k1ll3d_x.tmp"  # past every part to come
    live = parts / f".part-000001.parquet.{os.getppid()}.w0rk1ng_.tmp"  # a running writer's
    for path in (stale, live):
        path.write_text("half")
    store = SweepStore(tmp_path / "out")
    assert not stale.exists() and live.exists()
    scans: list[Path] = []
    monkeypatch.setattr(atomic, "remove_stale", lambda path: scans.append(path) or [])
    specs = bench_specs(3, 1.0, 50.0)
    for spec in specs:
        store.append([failed_row(spec, "boom", 0.0)])
    assert scans == []  # the folder is not scanned again per part
    assert sorted(p.name for p in parts.iterdir()) == [
        live.name, *(f"part-{k:06d}.parquet" for k in (1, 2, 3))
    ]  # fmt: skip
    table = read_sweep_table(store.out_dir)
    assert sorted(table.column("run_id").to_pylist()) == sorted(s.run_id for s in specs)
    assert set(table.column("error").to_pylist()) == {"boom"}

"""What a worker keeps between runs (robots, scenarios) is rebuilt when its file changes."""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from dask.distributed import LocalCluster

from coordtool.settings.robot import DEFAULT_ROBOT_TOML
from coordtool.sweep import (
    ClusterOptions,
    SweepOptions,
    expand,
    load_plan,
    rows_to_table,
    run_one,
    sweep_to_dir,
)
from coordtool.sweep.cache import StampedCache, file_stamp
from coordtool.sweep.resolve import cached_robot
from tests.sweep.sweep_helpers import frame_without_timing, sweep_frame


def _touch_later(path: Path, text: str) -> None:
    """Rewrite a file with a later modification time (even on a coarse clock)."""
    before = path.stat().st_mtime_ns
    path.write_text(text)
    os.utime(path, ns=(before + 10**9, before + 10**9))


def test_file_stamps(tmp_path: Path):
    f = tmp_path / "a.txt"
    assert file_stamp(f) == (-1, -1)
    f.write_text("one")
    first = file_stamp(f)
    assert first[1] == 3
    _touch_later(f, "two")
    assert file_stamp(f) != first
    folder = tmp_path / "bag"
    folder.mkdir()
    (folder / "metadata.yaml").write_text("x" * 5)
    (folder / "bag_0.db3").write_text("y" * 7)
    stamp = file_stamp(folder)
    assert stamp[1] == 12
    _touch_later(folder / "bag_0.db3", "y" * 7)  # same size, a later write
    assert file_stamp(folder) != stamp


def test_cache_rebuilds_only_on_change(tmp_path: Path):
    f = tmp_path / "value.txt"
    f.write_text("1")
    cache: StampedCache[str, int] = StampedCache(
        lambda p: int(Path(p).read_text()), lambda p, v: (p,), maxsize=2
    )
    assert cache.get(str(f)) == 1 and cache.get(str(f)) == 1 and cache.builds == 1
    _touch_later(f, "22")
    assert cache.get(str(f)) == 22 and cache.builds == 2
    f.unlink()
    with pytest.raises(FileNotFoundError):
        cache.get(str(f))  # a vanished file is not served from memory


def test_robot_rebuilt_when_its_toml_or_urdf_changes(tmp_path: Path):
    toml = tmp_path / "robot.toml"
    urdf = tmp_path / "msu_arm.urdf"
    shutil.copy(DEFAULT_ROBOT_TOML, toml)
    shutil.copy(DEFAULT_ROBOT_TOML.parent / "msu_arm.urdf", urdf)
    first = cached_robot(str(toml))
    assert cached_robot(str(toml)) is first
    home = "home = [0.0, -1.0, 0.0, -1.3, 0.0, -1.0, 0.0]"
    _touch_later(toml, toml.read_text().replace(home, home.replace("-1.3", "-1.2")))
    second = cached_robot(str(toml))
    assert second is not first and second.home[3] == -1.2
    limit = 'lower="-1.97" upper="1.97"'
    assert limit in urdf.read_text()
    _touch_later(urdf, urdf.read_text().replace(limit, 'lower="-1.5" upper="1.5"', 1))
    third = cached_robot(str(toml))
    assert third is not second and np.isclose(third.q_max, 1.5).any()
    assert not np.isclose(second.q_max, 1.5).any()
    assert cached_robot(str(toml)) is third


@pytest.mark.slow
def test_scenario_edited_between_sweeps_on_one_cluster(
    write_plan: Callable[..., Path], tmp_path: Path, cluster: LocalCluster
):
    """Workers outlive a sweep: the second sweep runs the edited scenario, not a cached one."""
    scenario = tmp_path / "mine.toml"
    text = ('name = "mine"\nduration_s = 2.0\nrate_hz = 50.0\n[commands]\nkind = "constant"\n'
            "twist = [0.0, 0.05, 0.0, 0.0, 0.0, 0.0]\n")  # fmt: skip
    scenario.write_text(text)
    plan = write_plan('scenario = "mine.toml"\n[grid]\nseed = [0, 1]\n')
    options = ClusterOptions(scheduler=cluster.scheduler_address)

    def direct() -> pd.DataFrame:
        specs = expand(load_plan(plan))
        return frame_without_timing(rows_to_table([r for s in specs for r in run_one(s)]))

    sweep_to_dir(SweepOptions(plan, tmp_path / "first", options))
    first = sweep_frame(tmp_path / "first")
    pd.testing.assert_frame_equal(first, direct(), check_exact=True)
    _touch_later(scenario, text.replace("0.05, 0.0, 0.0", "0.12, 0.0, 0.0"))
    sweep_to_dir(SweepOptions(plan, tmp_path / "second", options))
    second = sweep_frame(tmp_path / "second")
    pd.testing.assert_frame_equal(second, direct(), check_exact=True)
    assert (second["pos_rms_m"].to_numpy() != first["pos_rms_m"].to_numpy()).all()

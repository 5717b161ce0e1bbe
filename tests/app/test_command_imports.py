"""Each command imports its own machinery only: `simulate` loads no sweep engine or log reader."""

from __future__ import annotations

import os
import subprocess
import sys

NOT_FOR_SIMULATE = (
    "dask",
    "distributed",
    "pandas",
    "rosbags",
    "coordtool.logs.reader",
    "coordtool.logs.source",
    "coordtool.replay",
    "coordtool.sweep.engine",
    "coordtool.report",
    "roboticstoolbox",
    "spatialmath",
)
"""Modules a simulation does not use: the sweep's Dask client, the readers of robot logs
and rosbags (the run's log.mcap is written by logs.mcap_writer alone, with the message
definitions of logs.msgdefs), replay, the report, the Robotics
Toolbox (the bench's comparison, bench/rtb.py)."""


def _simulate(out, then: str) -> str:
    """Run `coordtool simulate` (1 s, into out) through the real entry point in a process of
    its own, then the code then there; its stdout."""
    code = (
        "import sys\n"
        "from coordtool.app.entry import main\n"
        f"sys.argv = ['coordtool', 'simulate', '--duration', '1', '--out', {str(out)!r}]\n"
        "try:\n"
        "    main()\n"
        "except SystemExit as err:\n"
        "    assert not err.code, err.code\n" + then
    )
    proc = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True, text=True, timeout=120, check=False, env=_unset_blas_threads(),
    )  # fmt: skip
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


def _unset_blas_threads() -> dict[str, str]:
    """This process's environment without OPENBLAS_NUM_THREADS: a command sets it itself."""
    return {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}


def test_simulate_does_not_import_dask_pandas_or_the_log_readers(tmp_path) -> None:
    """Through the real entry point, as `coordtool simulate` runs; the modules it loaded."""
    out = tmp_path / "run"
    stdout = _simulate(out, "print(' '.join(sorted(sys.modules)))\n")
    loaded = set(stdout.splitlines()[-1].split())
    assert "coordtool.logs.mcap_writer" in loaded  # the check sees what the run imported
    assert (out / "log.mcap").is_file()
    imported = sorted(
        m for m in loaded if any(m == n or m.startswith(f"{n}.") for n in NOT_FOR_SIMULATE)
    )
    assert imported == []


def test_the_cli_module_imports_no_command_machinery() -> None:
    """Importing the CLI (its --help) loads no simulation, sweep, log reader or typesys."""
    code = "import sys\nimport coordtool.app.cli\nprint(' '.join(sorted(sys.modules)))\n"
    proc = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True
    )
    loaded = set(proc.stdout.split())
    assert "coordtool.app.cli" in loaded
    heavy = ("dask", "distributed", "pandas", "pyarrow", "rosbags", "coordtool.sweep.runner")
    assert sorted(m for m in loaded if m.split(".")[0] in heavy or m in heavy) == []


def test_a_command_loads_no_cloud_filesystem_of_pyarrow(tmp_path) -> None:
    """`coordtool simulate` writes timeseries.parquet without pyarrow's S3, GCS, Azure or
    HDFS libraries mapped (app.process.without_cloud_filesystems); a plain import of
    pyarrow.parquet maps them, so the check can fail."""
    maps = "print(open('/proc/self/maps').read())\n"
    plain = subprocess.run(
        [sys.executable, "-c", "import pyarrow.parquet\n" + maps],
        capture_output=True, text=True, timeout=120, check=True,
    )  # fmt: skip
    assert "libarrow_s3" in plain.stdout
    out = tmp_path / "run"
    stdout = _simulate(out, maps)
    assert (out / "timeseries.parquet").is_file()
    assert "libparquet" in stdout
    mapped = [lib for lib in ("s3", "gcs", "azure", "hdfs") if f"libarrow_{lib}" in stdout]
    assert mapped == []


_THREADS = (
    "import os\n"
    "names = [open(f'/proc/self/task/{t}/comm').read().strip()"
    " for t in os.listdir('/proc/self/task')]\n"
    "print(names.count('python'))\n"
)
"""Code that prints how many of the process's threads are the interpreter's or BLAS's (those
of libraries that name theirs, jemalloc's, are not counted)."""


def test_a_command_runs_blas_on_its_own_thread(tmp_path) -> None:
    """`coordtool simulate` loads numpy with one BLAS thread (app.process.single_threaded_blas):
    a plain import of numpy starts OpenBLAS's threads on this multi-core machine, so the
    check can fail."""
    assert (os.cpu_count() or 1) > 1
    plain = subprocess.run(
        [sys.executable, "-c", "import numpy\n" + _THREADS],
        capture_output=True, text=True, timeout=120, check=True, env=_unset_blas_threads(),
    )  # fmt: skip
    assert int(plain.stdout) > 1
    out = tmp_path / "run"
    stdout = _simulate(out, _THREADS)
    assert (out / "log.mcap").is_file()
    assert int(stdout.splitlines()[-1]) == 1

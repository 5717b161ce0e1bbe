"""SWEEP.toml: expansion into run specs, and bad files -> one `error:` line naming the key."""

from __future__ import annotations

import hashlib
import json
import re
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest
from dask.distributed import LocalCluster

from coordtool.core.commands import BlockTarget
from coordtool.errors import BadConfigError, CoordtoolError
from coordtool.sweep import ClusterOptions, SweepOptions, expand, load_plan, run_id, sweep_to_dir
from coordtool.sweep.params import PARAMS, RunSettings, apply_value, apply_values
from coordtool.sweep.resolve import base_settings
from coordtool.sweep.spec import RunSpec, Setting, SourceKind, SourceRef
from coordtool.sweep.store import PARTS_DIR, SWEEP_FILE
from tests.support.cli import assert_one_line_error, run_cli

GRID = """
scenario = "straight-line"
[fixed]
duration_s = 2.0
[grid]
tau_b_s = [0.3, 0.5, 0.8]
k_b = { start = 1.0, stop = 9.0, num = 3 }
seed = [0, 1]
"""


def test_grid_expands_to_the_cartesian_product(write_plan: Callable[..., Path]):
    specs = expand(load_plan(write_plan(GRID)))
    assert len(specs) == 18 and [s.index for s in specs] == list(range(18))
    assert {s.value("k_b") for s in specs} == {1.0, 5.0, 9.0}
    assert all(s.value("duration_s") == 2.0 and s.value("rho_m") is None for s in specs)
    assert all(s.source.kind is SourceKind.SCENARIO for s in specs)
    ids = [s.run_id for s in specs]
    assert len(set(ids)) == 18 and all(len(i) == 16 for i in ids)
    # Ids hash the content, not the position: reordering the file keeps every id.
    reordered = GRID.replace("tau_b_s = [0.3, 0.5, 0.8]\n", "").replace(
        "seed = [0, 1]", "seed = [1, 0]\ntau_b_s = [0.8, 0.3, 0.5]"
    )
    again = expand(load_plan(write_plan(reordered, "other.toml")))
    assert {s.run_id for s in again} == set(ids) and [s.run_id for s in again] != ids


def test_random_draws_are_seeded_and_independent(write_plan: Callable[..., Path]):
    text = """
scenario = "spaceball"
[random]
draws = 50
draw_seed = 11
turning_efficiency = { low = 0.7, high = 0.95 }
seed = { low = 0, high = 1000 }
"""
    specs = expand(load_plan(write_plan(text)))
    eff = [s.value("turning_efficiency") for s in specs]
    seeds = [s.value("seed") for s in specs]
    assert len(specs) == 50 and all(0.7 <= e <= 0.95 for e in eff)  # type: ignore[operator]
    assert all(isinstance(v, int) and 0 <= v <= 1000 for v in seeds)
    assert len(set(eff)) == 50
    same = expand(load_plan(write_plan(text, "same.toml")))
    assert [s.run_id for s in same] == [s.run_id for s in specs]
    # Adding an axis leaves the draws of the others unchanged; another seed changes them.
    more = text + "k_a = { low = 1.0, high = 20.0, log = true }\n"
    added = expand(load_plan(write_plan(more, "more.toml")))
    assert [s.value("turning_efficiency") for s in added] == eff
    other = expand(load_plan(write_plan(text.replace("11", "12"), "seed12.toml")))
    assert [s.value("turning_efficiency") for s in other] != eff


BAD = [
    ('scenario = "straight-line"\n[grid]\ntau_b = [0.3, 0.5]\n',
     "[grid]: unknown parameter 'tau_b' (did you mean 'tau_b_s'?)"),
    ('scenario = "straight-line"\n[grid]\ntau_b_s = [0.3, 2.0]\n',
     "[grid] tau_b_s = 2: expected a value in [0.3, 1.0]"),
    ('scenario = "straight-line"\n[grid]\nseed = [0.5]\n',
     "[grid] seed = 0.5: expected a non-negative integer"),
    ('scenario = "straight-line"\n[random]\nk_b = { low = 1.0, high = 5.0 }\n',
     "[random] draws: missing"),
    ('scenario = "straight-line"\n[random]\ndraws = 3\nk_b = { low = 5.0, high = 1.0 }\n',
     "[random] k_b: low = 5.0, high = 1.0: expected low < high"),
    ('scenario = "straight-line"\n[fixed]\nrate_hz = 0\n',
     "[fixed] rate_hz = 0: expected a value > 0"),
    ('scenario = "straight-line"\n[fixed]\nk_r = 1.0\n[grid]\nk_r = [1.0, 2.0]\n',
     "[grid] k_r: already in [fixed]"),
    ('scenario = "no-such.toml"\n', "scenario = 'no-such.toml': no such file"),
    ('scenario = "straight-line"\nlogs = ["a.mcap"]\n', "give either scenario or logs"),
    ('scenario = "straight-line"\nworkers = 3\n', "unknown key 'workers'"),
    ('scenario = "straight-line"\n[grid\n', "not valid TOML"),
    ('scenario = "straight-line"\n[grid]\ntau_b_s = []\n', "[grid] tau_b_s = []: expected"),
]  # fmt: skip


@pytest.mark.parametrize(("text", "message"), BAD)
def test_bad_plan_is_one_error_line_naming_the_key(
    text: str, message: str, *, write_plan: Callable[..., Path], tmp_path: Path
):  # fmt: skip
    plan = write_plan(text)
    result = run_cli("sweep", plan, "--out", tmp_path / "out", in_process=True)
    assert assert_one_line_error(result, message).startswith(f"error: {plan}")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("extra", "message"),
    [(["--workers", "0"], "--workers 0: expected an integer >= 1"),
     (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
      "--workers and --scheduler: choose one"),
     (["--scheduler", "foo"], "--scheduler foo: cannot connect (missing port number")],
)  # fmt: skip
def test_bad_cluster_options(
    extra: list[str], message: str, *, write_plan: Callable[..., Path], tmp_path: Path
):  # fmt: skip
    plan = write_plan(GRID)
    result = run_cli("sweep", plan, "--out", tmp_path / "o", *extra, in_process=True)
    assert assert_one_line_error(result).startswith(f"error: {message}")
    assert not (tmp_path / "o").exists()  # nothing written when nothing could run


def test_existing_sweep_dir_is_refused_naming_the_flags(
    write_plan: Callable[..., Path], tmp_path: Path
):
    """A finished or unfinished sweep in --out is one line naming the command's flags;
    called from Python, the same checks name SweepOptions' fields. Nothing is started."""
    plan = write_plan(GRID)
    done, parts = tmp_path / "done", tmp_path / "parts"
    (done / SWEEP_FILE).parent.mkdir()
    (done / SWEEP_FILE).write_bytes(b"")
    (parts / PARTS_DIR).mkdir(parents=True)
    (parts / PARTS_DIR / "part-0.parquet").write_bytes(b"")
    line = assert_one_line_error(run_cli("sweep", plan, "--out", done, in_process=True))
    assert line == (f"error: --out {done}: already holds sweep.parquet; pass --resume to "
                    "continue that sweep, or choose another --out")  # fmt: skip
    line = assert_one_line_error(run_cli("sweep", plan, "--out", parts, in_process=True))
    assert line == (f"error: --out {parts}: holds rows of an unfinished sweep; pass --resume "
                    "to continue it")  # fmt: skip
    with pytest.raises(BadConfigError, match=r"^out_dir .*: already holds sweep.parquet; pass "
                       r"resume to continue that sweep, or choose another out_dir$"):  # fmt: skip
        sweep_to_dir(SweepOptions(plan, done))
    with pytest.raises(BadConfigError, match=r"^out_dir .*unfinished sweep; pass resume to"):
        sweep_to_dir(SweepOptions(plan, parts))


def test_library_messages_name_the_fields(write_plan: Callable[..., Path], tmp_path: Path):
    """Without labels the sweep's options are named by their fields (the command line's
    flags are app/flags.py's, tested through the CLI above and beside)."""
    with pytest.raises(BadConfigError, match=r"^max_runs 0: expected an integer >= 1$"):
        SweepOptions(Path("p.toml"), tmp_path, max_runs=0)
    with pytest.raises(BadConfigError, match=r"^workers 0: expected an integer >= 1$"):
        ClusterOptions(workers=0)
    with pytest.raises(BadConfigError, match=r"^workers and scheduler: choose one$"):
        ClusterOptions(workers=1, scheduler="tcp://127.0.0.1:1")
    with pytest.raises(BadConfigError, match=r"^labels: 'out'; expected one of workers, sch"):
        ClusterOptions(labels=(("out", "--out"),))
    with pytest.raises(BadConfigError, match=r"or raise the limit with max_runs$"):
        sweep_to_dir(SweepOptions(write_plan(GRID), tmp_path / "o", max_runs=2))
    with pytest.raises(CoordtoolError, match=r"^scheduler foo: cannot connect"):
        sweep_to_dir(SweepOptions(write_plan(GRID), tmp_path / "o",
                                  ClusterOptions(scheduler="foo")))  # fmt: skip
    assert not (tmp_path / "o").exists()


@pytest.mark.slow
def test_cli_end_to_end(write_plan: Callable[..., Path], tmp_path: Path, cluster: LocalCluster):
    """The installed command: a bad plan exits 1 with one line; a good one runs quietly."""
    bad = write_plan('scenario = "straight-line"\n[grid]\nturning_efficiency = [0.5]\n', "b.toml")
    proc = run_cli("sweep", bad, "--out", tmp_path / "x")
    assert proc.returncode == 1
    assert proc.stderr.strip().splitlines() == [
        f"error: {bad} [grid] turning_efficiency = 0.5: expected a value in [0.7, 1.0] "
        "(realised / commanded turning rate (0.7-1.0))"
    ]
    plan = write_plan('scenario = "straight-line"\n[fixed]\nduration_s = 2.0\nrate_hz = 50.0\n'
                      "[grid]\nseed = [0, 1]\n")  # fmt: skip
    out = tmp_path / "out"
    proc = run_cli("sweep", plan, "--out", out, "--scheduler", cluster.scheduler_address)
    assert proc.returncode == 0, proc.stderr
    assert "2 runs: 0 already done, 2 run, 0 failed" in proc.stdout
    assert proc.stderr == ""  # not a terminal: no progress bar, no Dask log lines


def _reference_id(spec: RunSpec) -> str:
    """The id's definition, through the json encoder (the engine writes the text itself)."""
    doc = {
        "source": [spec.source.kind.value, spec.source.location],
        "robot": spec.robot,
        "block_target": spec.block_target.value,
        "settings": [[s.name, s.value] for s in spec.settings],
    }
    text = json.dumps(doc, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def test_run_ids_are_the_hash_of_the_json_document(write_plan: Callable[..., Path]):
    """Ids of earlier sweeps stay valid (--resume): the same text as json.dumps gives."""
    text = """
scenario = ["straight-line", "spaceball"]
[fixed]
rate_hz = 50
duration_s = 1e-3
[grid]
seed = [0, 7, 123456789012]
k_b = [1.0, 0.1, 2.5e-7, 333.33333333333331]
[random]
draws = 20
draw_seed = 3
turning_efficiency = { low = 0.7, high = 0.95 }
k_a = { low = 1.0, high = 20.0, log = true }
"""
    specs = expand(load_plan(write_plan(text)))
    assert len(specs) == 2 * 3 * 4 * 20
    assert [s.run_id for s in specs] == [_reference_id(s) for s in specs]
    odd = SourceRef(SourceKind.LOG, '/data/ünïcode "quoted"\\path.mcap')
    settings = (Setting("k_b", 1e300), Setting("seed", 2**70), Setting("tau_b_s", 0.5))
    spec = RunSpec("", 0, odd, "/r/robot.toml", BlockTarget.ARM, settings)
    assert run_id(odd, spec.robot, "arm", settings) == _reference_id(spec)


def test_values_applied_at_once_equal_one_by_one():
    base = base_settings(SourceRef(SourceKind.SCENARIO, "spaceball"), BlockTarget.BASE)
    values = [("tau_b_s", 0.4), ("k_b", 3.0), ("seed", 5), ("k_a", 7.5), ("tau_a_s", 0.03),
              ("duration_s", 4.0), ("block_start_s", 2.0), ("k_b", 4.0)]  # fmt: skip
    one_by_one = base
    for name, value in values:
        one_by_one = apply_value(one_by_one, name, value)
    assert apply_values(base, values) == one_by_one
    assert apply_values(base, values).controller.k_b == 4.0  # the last value wins
    assert apply_values(base, []) == base
    with pytest.raises(BadConfigError, match=r"tau_base_s = 2\.0: expected a value in"):
        apply_values(base, [("k_b", 3.0), ("tau_b_s", 2.0)])
    with pytest.raises(BadConfigError, match="seed = -1: expected a value >= 0"):
        apply_values(base, [("seed", -1)])


SWEEP_DOC = Path(__file__).resolve().parents[2] / "docs" / "sweep.md"


def _doc_table() -> dict[str, str]:
    """docs/sweep.md's parameter table: name -> its "allowed" cell."""
    text = SWEEP_DOC.read_text()
    table = text[text.index("| parameter | what it sets | allowed |") :].split("\n\n")[0]
    allowed: dict[str, str] = {}
    for line in table.splitlines()[2:]:
        names, _, cell = (c.strip() for c in line.strip("|").split("|"))
        for name in re.findall(r"`(\w+)`", names):
            allowed[name] = cell
    return allowed


def _accepts(base: RunSettings, name: str, value: float) -> bool:
    try:
        apply_values(base, [(name, value)])
    except BadConfigError:
        return False
    return True


def test_docs_parameter_table_is_what_the_settings_allow():
    """Every sweepable parameter in docs/sweep.md, with the range the settings check."""
    allowed = _doc_table()
    assert list(allowed) == list(PARAMS)
    base = base_settings(SourceRef(SourceKind.SCENARIO, "straight-line"), BlockTarget.BASE)
    for name, cell in allowed.items():
        if m := re.fullmatch(r"(\S+) to (\S+)", cell):
            low, high = float(m[1]), float(m[2])
            inside = np.linspace(low, high, 5)
            outside = [low - max(1e-9, 1e-3 * abs(low)), high * (1 + 1e-6)]
        elif m := re.fullmatch(r"(integer )?>(=)? (\S+)", cell):
            bound = float(m[3])
            inside = np.array([bound, bound + 1, 1e6]) if m[2] else np.array([bound + 1e-9, 1e6])
            outside = [bound - 1] if m[2] else [bound, bound - 1]
        else:
            raise AssertionError(f"{name}: allowed {cell!r} is not a range the test reads")
        assert all(_accepts(base, name, v) for v in inside), (name, cell)
        assert not any(_accepts(base, name, v) for v in outside), (name, cell)

"""A seeded corpus of bad inputs, and its runner: every case exits 0 or with one error line.

Cases are made by code from real files (logs written by rosbags and the mcap library, the
shipped robot and scenario TOML, a result directory): truncations, byte flips, random
bytes after a magic, malformed metadata.yaml, TOML values of the wrong type or size,
malformed metrics.json, messages with bad values, bad flag values. Each is run through
the CLI in this process, with a timeout; the outcome is one of

- ``ok``: exit 0, or exit 1 with exactly one line ``error: ...`` and no traceback;
- ``traceback``: an exception escaped (or was printed), ``lines``: more than one line of
  error output or a status other than 0/1, ``hang``: no end within the timeout.

``make fuzz`` runs a big corpus (``python -m tests.reliability.corpus --size 1500``); the
test suite runs a small one (tests/reliability/test_corpus.py).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import random
import shutil
import signal
import sys
import tempfile
import time
import traceback
from collections import Counter
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

ROOT = Path(__file__).parents[2]
TIMEOUT_S = 60.0


@dataclass(frozen=True, slots=True)
class Case:
    """One bad input and the command that reads it."""

    name: str
    args: tuple[str, ...]


@dataclass(frozen=True, slots=True)
class Outcome:
    """What one case did."""

    case: Case
    kind: str  # ok, traceback, lines, hang
    status: int
    detail: str


# ---------------------------------------------------------------------------- bases


def _bases(work: Path) -> dict[str, Path]:
    """The good files every mutation starts from."""
    from coordtool.settings.robot import load_robot
    from tests.support.robotlogs import simulate_session, write_log

    robot = load_robot()
    session = simulate_session(robot, duration_s=3.0, block=None)
    logs = work / "bases"
    logs.mkdir()
    bases = {
        "mcap": write_log(logs, "plain", session, robot),
        "ros1": write_log(logs, "zero-stamps", session, robot),
        "ros2": write_log(logs, "sim-clock", session, robot),
        "own": ROOT / "sample_logs" / "spaceball.mcap",
    }
    robots = work / "robot"
    robots.mkdir()
    shutil.copy(ROOT / "coordtool" / "robots" / "msu_arm.urdf", robots)
    bases["robot"] = robots / "msu.toml"
    shutil.copy(ROOT / "coordtool" / "robots" / "msu.toml", bases["robot"])
    bases["scenario"] = ROOT / "coordtool" / "scenarios" / "spaceball.toml"
    return bases


# ------------------------------------------------------------------------ mutations


def _bytes_mutation(rng: random.Random, data: bytes) -> tuple[str, bytes]:
    n = len(data)
    kind = rng.choice(["truncate", "flip", "flip-many", "zero", "garbage", "insert", "head"])
    if kind == "truncate":
        cut = rng.randrange(0, n)
        return f"truncate@{cut}", data[:cut]
    if kind == "head":
        cut = rng.choice([1, 4, 8, 9, 13, 16, 17, 32, 64, 128])
        return f"head{cut}", data[:cut]
    out = bytearray(data)
    if kind in ("flip", "flip-many"):
        count = 1 if kind == "flip" else rng.choice([8, 64, 512])
        for _ in range(count):
            out[rng.randrange(n)] ^= 1 << rng.randrange(8)
        return f"{kind}{count}", bytes(out)
    if kind == "zero":
        at, size = rng.randrange(n), rng.choice([8, 64, 1024])
        out[at : at + size] = bytes(len(out[at : at + size]))
        return f"zero@{at}+{size}", bytes(out)
    if kind == "insert":
        at = rng.randrange(n)
        return f"insert@{at}", bytes(out[:at]) + rng.randbytes(rng.choice([1, 7, 100])) + bytes(
            out[at:]
        )
    magic = data[:13] if data.startswith(b"#ROSBAG") else data[:8]
    return "garbage", magic + rng.randbytes(rng.choice([0, 10, 1000, 20000]))


_WRONG_VALUES = (
    '"text"',
    "[]",
    "[1, 2]",
    "{}",
    "true",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "nan",
    "inf",
    "123456789012345678",
    '"' + "x" * 5000 + '"',
    "[[1], [2]]",
    '["a", "b"]',
)


def _toml_mutation(rng: random.Random, text: str) -> tuple[str, str]:
    lines = text.splitlines()
    keyed = [i for i, line in enumerate(lines) if "=" in line and not line.lstrip().startswith("#")]
    kind = rng.choice(["value", "value", "value", "drop", "unknown", "truncate", "table"])
    if kind == "truncate":
        cut = rng.randrange(len(text))
        return f"truncate@{cut}", text[:cut]
    if kind == "unknown":
        i = rng.choice(keyed)
        lines.insert(i + 1, "no_such_key = 1")
        return f"unknown@{i}", "\n".join(lines)
    if kind == "table":
        lines.append(rng.choice(["[base]", "[mount]", "[joints.arm_joint_1]", "[[events]]"]))
        lines.append(f"x = {rng.choice(_WRONG_VALUES)}")
        return "table", "\n".join(lines)
    i = rng.choice(keyed)
    key = lines[i].split("=", 1)[0]
    if kind == "drop":
        del lines[i]
        return f"drop:{key.strip()}", "\n".join(lines)
    value = rng.choice(_WRONG_VALUES)
    lines[i] = f"{key}= {value}"
    return f"{key.strip()}={value[:12]}", "\n".join(lines)


def _metadata_mutation(rng: random.Random, text: str) -> tuple[str, str]:
    lines = text.splitlines()
    i = rng.randrange(len(lines))
    kind = rng.choice(["value", "drop", "huge", "garbage", "truncate"])
    if kind == "huge":
        return "huge-counts", "\n".join(
            line.replace(line.split(":")[-1], " 1000000000000") if "message_count" in line else line
            for line in lines
        )
    if kind == "drop":
        del lines[i]
        return f"drop@{i}", "\n".join(lines)
    if kind == "garbage":
        return "garbage", "\x00{[:" + rng.randbytes(50).hex()
    if kind == "truncate":
        return f"truncate@{i}", "\n".join(lines[:i])
    head = lines[i].split(":", 1)[0]
    lines[i] = f"{head}: {rng.choice(['-5', 'abc', '[]', '{}', '1e400', 'null', '~'])}"
    return f"value@{i}", "\n".join(lines)


def _metrics_mutation(rng: random.Random, doc: dict) -> tuple[str, str]:
    kind = rng.choice(["type", "drop", "deep", "huge", "text"])
    paths = []

    def walk(obj: object, path: tuple) -> None:
        if isinstance(obj, dict):
            for k, v in obj.items():
                paths.append((*path, k))
                walk(v, (*path, k))

    walk(doc, ())
    path = rng.choice(paths)
    parent = doc
    for k in path[:-1]:
        parent = parent[k]
    if kind == "drop":
        del parent[path[-1]]
    elif kind == "deep":
        deep: object = 1
        for _ in range(rng.choice([50, 500, 5000])):
            deep = {"k": deep}
        parent[path[-1]] = deep
    elif kind == "huge":
        parent[path[-1]] = rng.choice([1e308, -1e308, 10**30, [], [1e308] * 3])
    elif kind == "text":
        return "not-json", json.dumps(doc)[: rng.randrange(200)]
    else:
        parent[path[-1]] = rng.choice(["x", None, True, [], {}, [None], -1])
    try:
        text = json.dumps(doc)
    except RecursionError:
        text = '{"schema": ' + '{"k": ' * 5000 + "1" + "}" * 5001
    return f"{kind}:{'.'.join(map(str, path))[:40]}", text


_FLAG_VALUES = ("abc", "", "-1", "0", "nan", "inf", "1e300", "1e-300", "--", "base:", "x" * 300)


def _flag_case(rng: random.Random, out: Path) -> tuple[str, ...]:
    command = rng.choice(["simulate", "replay-flags", "info-flags", "report-flags"])
    flag, value = rng.choice(
        [
            ("--seed", rng.choice(_FLAG_VALUES)),
            ("--rate", rng.choice(_FLAG_VALUES)),
            ("--duration", rng.choice(_FLAG_VALUES)),
            ("--block", rng.choice(["base:1-", "base:-", "arm:a-b", "base:5-1", "x:1-2", "base"])),
            ("--scale", rng.choice(_FLAG_VALUES)),
            ("--base-from", rng.choice(_FLAG_VALUES)),
            ("--time", rng.choice(_FLAG_VALUES)),
            ("--command-frame", rng.choice(_FLAG_VALUES)),
            ("--joint-map", rng.choice(["a", "=b", "a=", "a=b=c", "arm_joint_1=nope"])),
            ("--twist-topic", rng.choice(["/nope", "", "/odom"])),
            ("--robot", rng.choice(["/nonexistent.toml", "/dev/null", str(ROOT)])),
            ("--no-such-flag", "1"),
        ]
    )
    log = str(ROOT / "sample_logs" / "spaceball.mcap")
    if command == "simulate":
        return ("simulate", "--duration", "0.3", flag, value, "--out", str(out))
    if command == "replay-flags":
        return ("replay", log, flag, value, "--rate", "20", "--out", str(out))
    if command == "info-flags":
        return ("info", log, flag, value)
    return ("report", log, "--html", str(out / "r.html"))


# ---------------------------------------------------------------------------- cases


def make_cases(work: Path, size: int, seed: int) -> list[Case]:
    """``size`` cases built in ``work`` from the bases, reproducibly for a seed."""
    rng = random.Random(seed)
    bases = _bases(work)
    result_dir = work / "result"
    cases: list[Case] = []
    made = work / "cases"
    made.mkdir()
    kinds = (
        (["log"] * 50 + ["message"] * 8 + ["metadata"] * 8 + ["robot"] * 12 + ["scenario"] * 6)
        + ["metrics"] * 4
        + ["flags"] * 8
        + ["special"] * 4
    )
    for k in range(size):
        kind = rng.choice(kinds)
        where = made / f"{k:05d}"
        where.mkdir()
        out = where / "out"
        if kind == "log":
            name = rng.choice(["mcap", "ros1", "own", "ros2"])
            base = bases[name]
            if base.is_dir():
                target = where / base.name
                shutil.copytree(base, target)
                inner = next(p for p in target.iterdir() if p.suffix in (".db3", ".mcap"))
                label, data = _bytes_mutation(rng, inner.read_bytes())
                inner.write_bytes(data)
            else:
                target = where / base.name
                label, data = _bytes_mutation(rng, base.read_bytes())
                target.write_bytes(data)
            replay = rng.random() < 0.1
            args = (
                ("replay", str(target), "--rate", "20", "--out", str(out))
                if replay
                else ("info", str(target))
            )
            cases.append(Case(f"log/{name}/{label}", args))
        elif kind == "message":
            target, label = _message_case(rng, where, bases)
            cases.append(Case(f"message/{label}", ("replay", str(target), "--out", str(out))))
        elif kind == "metadata":
            target = where / "bag"
            shutil.copytree(bases["ros2"], target)
            meta = target / "metadata.yaml"
            label, text = _metadata_mutation(rng, meta.read_text())
            meta.write_text(text)
            cases.append(Case(f"metadata/{label}", ("info", str(target))))
        elif kind == "robot":
            shutil.copy(bases["robot"].with_name("msu_arm.urdf"), where)
            label, text = _toml_mutation(rng, bases["robot"].read_text())
            (where / "robot.toml").write_text(text)
            cases.append(Case(f"robot/{label}", ("robot", "check", str(where / "robot.toml"))))
        elif kind == "scenario":
            label, text = _toml_mutation(rng, bases["scenario"].read_text())
            (where / "s.toml").write_text(text)
            args = ("simulate", "--scenario", str(where / "s.toml"), "--duration", "0.3")
            cases.append(Case(f"scenario/{label}", (*args, "--out", str(out))))
        elif kind == "metrics":
            if not result_dir.exists():
                _run_quiet(("simulate", "--duration", "0.5", "--out", str(result_dir)))
            target = where / "run"
            shutil.copytree(result_dir, target)
            label, text = _metrics_mutation(
                rng, json.loads((result_dir / "metrics.json").read_text())
            )
            (target / "metrics.json").write_text(text)
            cases.append(Case(f"metrics/{label}", ("report", str(target), "--html", str(out))))
        elif kind == "flags":
            args = _flag_case(rng, out)
            cases.append(Case(f"flags/{' '.join(args[:4])[:60]}", args))
        else:
            cases.append(_special_case(rng, where, bases))
    return cases


def _message_case(rng: random.Random, where: Path, bases: dict[str, Path]) -> tuple[Path, str]:
    """A log whose bytes are valid but one message holds a bad value."""
    from coordtool.settings.robot import load_robot
    from tests.reliability.logfiles import edit, session_messages, write_mcap
    from tests.support.robotlogs import simulate_session

    if not _SESSION:
        robot = load_robot()
        _SESSION.extend(
            session_messages(simulate_session(robot, duration_s=3.0, block=None), robot)
        )
    msgs = [(t, topic, typ, _copy(m)) for t, topic, typ, m in _SESSION]
    bad = rng.choice([float("nan"), float("inf"), 1e300, -1e300, 1e12, 0.0, -0.0])
    topic, change = rng.choice(
        [
            ("/odom", lambda m: setattr(m.pose.pose.orientation, "w", bad)),
            ("/odom", lambda m: setattr(m.pose.pose.position, "x", bad)),
            ("/odom", lambda m: setattr(m.header.stamp, "sec", -rng.randrange(1, 2**31))),
            ("/joint_states", lambda m: m.position.__setitem__(0, bad)),
            ("/joint_states", lambda m: setattr(m, "name", [*m.name[:-1], m.name[0]])),
            ("/joint_states", lambda m: setattr(m, "name", m.name[:-3])),
            ("/joint_states", lambda m: setattr(m, "name", [])),
            ("/spacenav/twist", lambda m: setattr(m.twist.linear, "x", bad)),
            ("/spacenav/twist", lambda m: setattr(m.header.stamp, "sec", 0)),
        ]
    )
    count = sum(1 for m in msgs if m[1] == topic)
    index = rng.randrange(count)
    edit(msgs, topic, index, change)
    return write_mcap(where / "m.mcap", msgs), f"{topic}#{index}:{bad}"


_SESSION: list = []  # the good messages, made once


def _copy(msg: object) -> object:
    import copy

    return copy.deepcopy(msg)


def _special_case(rng: random.Random, where: Path, bases: dict[str, Path]) -> Case:
    import os

    kind = rng.choice(["fifo", "empty", "dir", "dev", "symlink-loop", "upper"])
    if kind == "fifo":
        path = where / "f.mcap"
        os.mkfifo(path)
    elif kind == "empty":
        path = where / "e.mcap"
        path.write_bytes(b"")
    elif kind == "dir":
        path = where / "folder"
        path.mkdir()
    elif kind == "dev":
        path = Path("/dev/zero")
    elif kind == "symlink-loop":
        path = where / "loop.mcap"
        os.symlink(path, path)
    else:
        path = where / "UPPER.MCAP"
        shutil.copy(bases["mcap"], path)
    return Case(f"special/{kind}", ("info", str(path)))


# ---------------------------------------------------------------------------- runner


class _Hang(BaseException):
    """Raised by the alarm: the case did not end in time."""


def _alarm(signum: int, frame: object) -> None:
    raise _Hang


def _run_quiet(args: tuple[str, ...]) -> tuple[int, str, str]:
    from tests.support.cli import run_cli

    result = run_cli(*args, in_process=True)
    return result.returncode, result.stdout, result.stderr


def run_case(case: Case, timeout_s: float = TIMEOUT_S) -> Outcome:
    """Run one case in this process; classify what it did."""
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    try:
        status, _, err = _run_quiet(case.args)
    except _Hang:
        return Outcome(case, "hang", -1, f"no end within {timeout_s:g} s")
    except BaseException as exc:  # an exception main() let through: a traceback
        where = traceback.extract_tb(exc.__traceback__)[-3:]
        at = " < ".join(f"{Path(f.filename).name}:{f.lineno}" for f in reversed(where))
        return Outcome(case, "traceback", -1, f"{type(exc).__name__}: {exc} at {at}"[:400])
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    lines = [line for line in err.splitlines() if line.strip()]
    if "Traceback" in err:
        return Outcome(case, "traceback", status, err[-300:])
    if status == 0:
        return Outcome(case, "ok", status, "")
    if status == 1 and len(lines) == 1 and lines[0].startswith("error: "):
        return Outcome(case, "ok", status, lines[0][:200])
    return Outcome(case, "lines", status, " | ".join(lines)[:300])


def run_corpus(
    size: int, seed: int, timeout_s: float = TIMEOUT_S, start: int = 0
) -> Iterator[Outcome]:
    """Build and run a corpus in a temporary folder; yields each outcome from case start.

    Each case's index and name go to stderr before it runs, so that a crash of the
    interpreter itself (a segfault) names its case; ``--start`` resumes after it.
    """
    with tempfile.TemporaryDirectory(prefix="coordtool-corpus-") as tmp:
        cases = make_cases(Path(tmp), size, seed)
        for index, case in enumerate(cases[start:], start):
            print(f"case {index} {case.name}", file=sys.stderr, flush=True)
            yield run_case(case, timeout_s)


def main(argv: list[str] | None = None) -> int:
    """``python -m tests.reliability.corpus``: run a corpus, print failures, exit 1 on any."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=1500)
    parser.add_argument("--seed", type=int, default=15)
    parser.add_argument("--timeout", type=float, default=TIMEOUT_S)
    parser.add_argument("--start", type=int, default=0, help="resume at this case")
    ns = parser.parse_args(argv)
    kinds: Counter[str] = Counter()
    started = time.monotonic()
    failures: list[Outcome] = []
    for outcome in run_corpus(ns.size, ns.seed, ns.timeout, ns.start):
        kinds[outcome.kind] += 1
        if outcome.kind != "ok":
            failures.append(outcome)
            print(f"{outcome.kind}: {outcome.case.name}: {outcome.detail}", flush=True)
    print(
        f"{sum(kinds.values())} cases in {time.monotonic() - started:.0f} s: "
        + ", ".join(f"{k} {v}" for k, v in sorted(kinds.items())),
        flush=True,
    )
    return 1 if failures else 0


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    with contextlib.suppress(KeyboardInterrupt):
        sys.exit(main())

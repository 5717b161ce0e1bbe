"""The one way the tests run coordtool's CLI, and the one check of an `error: ...` line."""

from __future__ import annotations

import contextlib
import io
import os
import subprocess
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path

# the console script pip installs beside this interpreter: what a user runs
COORDTOOL = Path(sys.executable).with_name("coordtool")
# wide enough that no line the CLI prints is wrapped
_COLUMNS = "200"


@dataclass(frozen=True, slots=True)
class CliResult:
    """Exit status and output of one `coordtool` call."""

    returncode: int
    stdout: str
    stderr: str


def _env(env: Mapping[str, str] | None) -> dict[str, str]:
    full = {k: v for k, v in os.environ.items() if k != "SPNAV_SOCKET"}
    full["COLUMNS"] = _COLUMNS
    full.update(env or {})
    return full


def start_cli(
    *args: str | Path, env: Mapping[str, str] | None = None, cwd: Path | None = None
) -> subprocess.Popen[str]:
    """`coordtool ARGS...` started as its own process (stdout and stderr piped, not a TTY).

    Its SIGINT is as a terminal's (tests/conftest.py undoes an inherited SIG_IGN).
    """
    return subprocess.Popen(
        [str(COORDTOOL), *(str(a) for a in args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=_env(env),
        cwd=cwd,
    )


def run_cli(
    *args: str | Path,
    env: Mapping[str, str] | None = None,
    cwd: Path | None = None,
    timeout: float = 600.0,
    in_process: bool = False,
) -> CliResult:
    """`coordtool ARGS...` to its end, output captured (not a TTY: no progress bars).

    Args:
        env: variables set on top of this process's (SPNAV_SOCKET is never inherited).
        in_process: call the CLI's main() in this interpreter instead: the same status
            and output, without an interpreter's start-up; the default proves the
            installed console script works end to end.
    """
    if not in_process:
        proc = start_cli(*args, env=env, cwd=cwd)
        try:
            out, err = proc.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            raise
        return CliResult(proc.returncode, out, err)
    from coordtool.app.cli import main

    out_buf, err_buf = io.StringIO(), io.StringIO()
    code: int | str | None = 0
    with (
        _patched(["coordtool", *(str(a) for a in args)], _env(env), cwd),
        contextlib.redirect_stdout(out_buf),
        contextlib.redirect_stderr(err_buf),
    ):
        try:
            main()
        except SystemExit as exit_:
            code = exit_.code
    return CliResult(code if isinstance(code, int) else 1, out_buf.getvalue(), err_buf.getvalue())


@contextlib.contextmanager
def _patched(argv: list[str], env: dict[str, str], cwd: Path | None) -> Iterator[None]:
    old_argv, old_env, old_cwd = sys.argv, dict(os.environ), Path.cwd()
    sys.argv = argv
    os.environ.clear()
    os.environ.update(env)
    if cwd is not None:
        os.chdir(cwd)
    try:
        yield
    finally:
        sys.argv = old_argv
        os.environ.clear()
        os.environ.update(old_env)
        os.chdir(old_cwd)


def assert_one_line_error(result: CliResult | str, *fragments: str) -> str:
    """Exit status 1 and one line `error: ...` naming the fragments, no traceback.

    Args:
        result: a finished call, or (for a caller that has only that) its stderr.

    Returns:
        The error line.
    """
    stderr = result if isinstance(result, str) else result.stderr
    if not isinstance(result, str):
        assert result.returncode == 1, (result.returncode, result.stdout, result.stderr)
    lines = [line for line in stderr.splitlines() if line.strip()]
    assert len(lines) == 1, stderr
    assert lines[0].startswith("error: "), stderr
    assert "Traceback" not in stderr
    for fragment in fragments:
        assert fragment in lines[0], (fragment, lines[0])
    return lines[0]

"""The coordtool command line: each command parses options, calls one library function, prints."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console

from coordtool.errors import CoordtoolError

app = typer.Typer(
    name="coordtool",
    help="Coordinate a nonholonomic mobile base and an on-board arm: simulate, replay, report.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
console = Console()
err_console = Console(stderr=True)

_DEBUG = {"on": False}


@app.callback()
def _root(
    debug: Annotated[bool, typer.Option("--debug", help="Show tracebacks on errors.")] = False,
) -> None:
    _DEBUG["on"] = debug


def progress_enabled() -> bool:
    """Progress bars only on a terminal; quiet when piped."""
    return sys.stderr.isatty()


def main() -> None:
    """Entry point: run the app, turning CoordtoolError into one `error: ...` line, exit 1."""
    try:
        app(standalone_mode=False)
    except CoordtoolError as err:
        if _DEBUG["on"]:
            raise
        err_console.print(f"error: {err}", markup=False, highlight=False, soft_wrap=True)
        sys.exit(1)
    except typer.Abort:
        err_console.print("error: aborted", markup=False, highlight=False)
        sys.exit(1)
    except KeyboardInterrupt:
        err_console.print("error: interrupted", markup=False, highlight=False)
        sys.exit(130)
    except Exception as err:  # click usage errors carry their own exit code
        import click

        if isinstance(err, click.exceptions.Exit):
            sys.exit(err.exit_code)
        if isinstance(err, click.ClickException):
            err.show()
            sys.exit(err.exit_code)
        raise



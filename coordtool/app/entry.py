"""The `coordtool` executable: the process is set up before the command line is imported."""

from __future__ import annotations

from coordtool.app.process import command_process

__all__ = ["main"]


def main() -> None:
    """Set the process up (app.process.command_process), then run the command line.

    The set-up comes first because importing app.cli loads numpy, which reads its BLAS
    thread count as it loads.
    """
    command_process()
    from coordtool.app.cli import main as run_cli

    run_cli()

"""The exceptions coordtool raises; the CLI turns each into one `error: ...` line."""

from __future__ import annotations

__all__ = ["BadConfigError", "BadLogError", "BadResultError", "CoordtoolError", "MissingTopicError"]


class CoordtoolError(Exception):
    """Root of every error coordtool reports to the user (exit status 1)."""


class BadConfigError(CoordtoolError):
    """A robot, plant, scenario or sweep setting is malformed or out of range."""


class BadLogError(CoordtoolError):
    """A robot log cannot be read or holds invalid data."""


class MissingTopicError(BadLogError):
    """A log lacks a topic the command needs, or several topics fit and none is chosen."""


class BadResultError(CoordtoolError):
    """A result directory (metrics.json, timeseries.parquet) is missing or inconsistent."""

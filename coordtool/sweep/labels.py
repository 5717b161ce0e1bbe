"""How a sweep's messages name its settings: by their fields, unless the caller labels them.

The command line passes its flags (app/flags.py: ``--out`` for ``out_dir``); a library
caller sees the fields' names.
"""

from __future__ import annotations

from collections.abc import Sequence

from coordtool.errors import BadConfigError

__all__ = ["Labels", "check_labels", "label_of"]

Labels = tuple[tuple[str, str], ...]
"""(field, text) pairs: the text naming each field in messages."""


def check_labels(labels: Labels, fields: Sequence[str]) -> None:
    """Refuse a label of a field that is not among ``fields``.

    Raises:
        BadConfigError: one line naming the field and those allowed.
    """
    for name, _ in labels:
        if name not in fields:
            raise BadConfigError(f"labels: {name!r}; expected one of {', '.join(fields)}")


def label_of(labels: Labels, name: str) -> str:
    """The text naming field ``name`` (its own name when unlabelled)."""
    return dict(labels).get(name, name)

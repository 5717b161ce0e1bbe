"""The typed context the HTML template is rendered from."""

from __future__ import annotations

from dataclasses import dataclass

from markupsafe import Markup

from coordtool.results.model import SettingsGroup

__all__ = [
    "Cell",
    "ComparisonSection",
    "FigureBlock",
    "PageContext",
    "RunSection",
    "Table",
    "TableRow",
]


@dataclass(frozen=True, slots=True)
class Cell:
    """One table cell; ``best`` marks the better value of its row (or group)."""

    text: str
    best: bool = False


@dataclass(frozen=True, slots=True)
class TableRow:
    """A labelled table row."""

    label: str
    unit: str
    cells: tuple[Cell, ...]


@dataclass(frozen=True, slots=True)
class Table:
    """A table: two label columns, then one column per header entry.

    Attributes:
        corner: titles of the two label columns, e.g. ("metric", "unit").
        header: one title per data column.
        rows: the rows; a row with an empty label continues the group above it.
        note: a short line under the table.
    """

    corner: tuple[str, str]
    header: tuple[str, ...]
    rows: tuple[TableRow, ...]
    note: str = ""


@dataclass(frozen=True, slots=True)
class FigureBlock:
    """A rendered figure on the page.

    Attributes:
        key: identifier (also the PNG file stem).
        title: heading.
        caption: one or two sentences saying what is drawn.
        svg: inline SVG markup.
    """

    key: str
    title: str
    caption: str
    svg: Markup


@dataclass(frozen=True, slots=True)
class RunSection:
    """Everything the page shows about one result directory."""

    anchor: str
    label: str
    directory: str
    scenario: str
    source: str
    source_sha256: str
    coordtool_version: str
    facts: tuple[tuple[str, str], ...]
    headline: str
    warnings: tuple[str, ...]
    metrics: Table
    figures: tuple[FigureBlock, ...]
    settings: tuple[SettingsGroup, ...]


@dataclass(frozen=True, slots=True)
class ComparisonSection:
    """The cross-run part of the page (only with several directories)."""

    table: Table
    figures: tuple[FigureBlock, ...]


@dataclass(frozen=True, slots=True)
class PageContext:
    """The whole page."""

    title: str
    report_version: str
    runs: tuple[RunSection, ...]
    comparison: ComparisonSection | None

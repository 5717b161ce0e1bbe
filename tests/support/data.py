"""Test data kept in the repository (tests/data/)."""

from __future__ import annotations

from pathlib import Path

DATA = Path(__file__).parents[1] / "data"
# PlotJuggler's sample logs (MPL-2.0, see tests/data/thirdparty/README.md)
THIRD_PARTY = DATA / "thirdparty"

"""Growing tables indexed by progress s: node rows and the projection polyline (eq. 15)."""

from __future__ import annotations

from coordtool.kernels.polyline import Polyline, Projection
from coordtool.kernels.rows import RowTable

__all__ = ["Polyline", "Projection", "RowTable"]

"""Turn matplotlib figures into self-contained SVG text or 300 dpi PNG bytes."""

from __future__ import annotations

import html
import io
import re

import matplotlib as mpl
from matplotlib.figure import Figure

__all__ = ["PNG_DPI", "render_png", "render_svg"]

PNG_DPI = 300
_SVG_START = re.compile(r"<svg\b")
_PATH_DATA = re.compile(r'(\sd|\spoints)="([^"]*)"')
_DECIMALS = re.compile(r"(?<=\.\d)\d+")
_ID_REFS = re.compile(r'(\sid="|\shref="#|url\(#)(?=[^"()]+)')
# No creation date, no RDF block: the SVG holds no URLs but its namespaces.
_NO_METADATA = {"Creator": None, "Date": None, "Format": None, "Type": None}


def render_svg(fig: Figure, salt: str, label: str = "") -> str:
    """Render a figure as an inline ``<svg>`` element.

    Args:
        fig: the figure.
        salt: unique per figure on a page: it prefixes every element id (and every
            reference to one) so that inline SVGs never collide; also makes the output
            deterministic.
        label: accessible name of the figure (``role="img"`` with ``aria-label``).

    Returns:
        SVG markup starting at ``<svg`` (no XML prolog or doctype), text kept as text.
    """
    buf = io.StringIO()
    with mpl.rc_context({"svg.fonttype": "none", "svg.hashsalt": salt}):
        fig.savefig(buf, format="svg", metadata=_NO_METADATA)
    text = buf.getvalue()
    match = _SVG_START.search(text)
    svg = _compact_paths(text[match.start() :] if match else text)
    svg = _ID_REFS.sub(lambda m: f"{m.group(1)}{salt}-", svg)
    if label:
        svg = svg.replace("<svg", f'<svg role="img" aria-label="{html.escape(label)}"', 1)
    return svg


def _compact_paths(svg: str) -> str:
    """Cut path coordinates to 0.1 pt (invisible) and drop line breaks: half the size."""

    def attribute(m: re.Match[str]) -> str:
        data = _DECIMALS.sub("", m.group(2))
        return f'{m.group(1)}="{" ".join(data.split())}"'

    return _PATH_DATA.sub(attribute, svg)


def render_png(fig: Figure, dpi: int = PNG_DPI) -> bytes:
    """Render a figure as PNG bytes at ``dpi`` (300 by default, for papers)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return buf.getvalue()

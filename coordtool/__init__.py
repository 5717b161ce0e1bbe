"""coordtool: coordination of a nonholonomic mobile base and an on-board arm (Jia, Xi, Nieves)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("coordtool")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0+source"

__all__ = ["__version__"]

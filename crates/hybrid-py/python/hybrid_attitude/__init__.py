"""Robust hybrid attitude control for multirotors: the hybrid-attitude engine from Python."""

from ._core import __version__

__all__ = ["__version__"]

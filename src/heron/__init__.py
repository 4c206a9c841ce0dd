"""HERON: human-robot collaboration with efficient and resilient optimisation."""

from heron.errors import HeronError

__version__ = "0.1.0"

__all__ = ["HeronError", "__version__"]

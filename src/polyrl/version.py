"""polyrl's version: one place, importing nothing, so that any layer may read it."""

__version__ = "0.1.0"

"""SAQ controller: semi-active suspension control-law node."""

__version__ = "0.1.0"

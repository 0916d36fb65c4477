"""SAQ plant: 2-DOF quarter-car plant node with semi-active damper (Rengarajan 1991)."""

__version__ = "0.1.0"

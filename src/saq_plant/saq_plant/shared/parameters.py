"""Node parameter tables: the one home of each node parameter's type, default, description
and range.

A node declares its parameters from its table (``saq_plant.shared.ros_support.
declare_and_read``: ROS descriptors with the ranges), and its configuration dataclass
takes every default from the same table (:func:`defaults`, :func:`with_defaults`), so a
default is written once.  The documentation's parameter tables are generated from them
too.  Plain Python: no ROS here.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["ParameterTable", "defaults", "with_defaults"]

#: name -> (type, default, description, (low, high) or None for strings and bools).
ParameterTable = Mapping[str, tuple[type, Any, str, "tuple[float, float] | None"]]


def defaults(table: ParameterTable) -> dict[str, Any]:
    """Every parameter's default: name -> value."""
    return {name: spec[1] for name, spec in table.items()}


def with_defaults(table: ParameterTable, values: Mapping[str, Any]) -> dict[str, Any]:
    """``values`` with every parameter of ``table`` it lacks filled in with its default."""
    return {**defaults(table), **values}

"""Laws of the sky-hook / groundhook family beyond the thesis.

Groundhook (the mirror of the sky-hook type 1, damping the unsprung mass against the
ground) and the hybrid sky-hook/groundhook blend (Ahmadian et al.).  Gains are
dimensionless as in the thesis: c = 2 zeta w1 m1.
"""

from __future__ import annotations

from .base import Law

__all__ = ["LAWS"]

#: This module's laws, in listing order (the registry collects them).
LAWS: tuple[type[Law], ...] = ()

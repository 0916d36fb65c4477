"""What the exact engine needs to know of a law's kind, in plain Python (no numpy: the law
registry imports it, and ``saq laws`` stays fast).

The kinds themselves are objects of ``saq_controller.laws.kinds``; the plant's own devices
(``saq_plant.model.stepper``) use :class:`DeviceKind`.  Both satisfy :class:`KindLike`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

__all__ = ["SLIDING_ACCOUNTS", "KindLike", "DeviceKind"]

#: What a Filippov sliding mode on a channel's surfaces is accounted as (``PeriodResult.
#: sliding_time``): ``lock-up`` (a force-commanded damper holds vr = 0 with the force
#: Eq. 2.16 requires, §2.5), ``switching`` (an on-off law: the limit of infinitely fast
#: switching, §3.4.1), ``stick`` (guide friction, Eq. 5.2), ``none`` (not reported).
SLIDING_ACCOUNTS = ("lock-up", "switching", "stick", "none")


class KindLike(Protocol):
    """What the engine needs of a law's kind (``saq_controller.laws.kinds``): its name,
    what its sliding modes are (one of ``SLIDING_ACCOUNTS``), and whether its force
    switches at all (a passive law's does not: its own linear response starts the
    steady-state search, ``saq_plant.model.steady.starts``)."""

    name: str
    sliding: str
    switches: bool


@dataclass(frozen=True)
class DeviceKind:
    """A kind for the plant's own devices (``saq_plant.model.stepper``), which are not
    registry laws: the same three facts as ``KindLike``."""

    name: str
    sliding: str = "none"
    switches: bool = True

    def __post_init__(self) -> None:
        if self.sliding not in SLIDING_ACCOUNTS:
            raise ValueError(f"sliding must be one of {SLIDING_ACCOUNTS} (got {self.sliding!r})")

"""Semi-active control laws: the protocol (``base``), the laws, and the registry.

Every law only dissipates (F_d * vr >= 0 whenever F_d != 0; tests check it on
trajectories).  ``LAWS`` maps names to law classes; ``make_law`` builds one from
dimensionless gains.  See ``base`` for what a law declares.
"""

from .base import GAIN_SCALES, DamperCharacteristic, ForceSpec, Gain, Law, LawError
from .registry import LAWS, LawChoice, describe_laws, format_laws, gain_table, law_class, make_law, table_dampers
from .thesis import OnOffType2, OnOffType2Star, OnOffType4, Passive, SkyHookType1, SpringCancelType3

__all__ = [
    "GAIN_SCALES", "DamperCharacteristic", "ForceSpec", "Gain", "Law", "LawError",
    "LAWS", "LawChoice", "describe_laws", "format_laws", "gain_table", "law_class", "make_law", "table_dampers",
    "Passive", "SkyHookType1", "OnOffType2", "OnOffType2Star", "SpringCancelType3", "OnOffType4",
]

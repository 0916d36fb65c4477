"""Semi-active control laws: the protocol (``base``), the laws, and the registry.

Every law only dissipates (F_d * vr >= 0 whenever F_d != 0; tests check it on
trajectories).  ``LAWS`` maps names to law classes; ``make_law`` builds one from
dimensionless gains.  See ``base`` for what a law declares and ``kinds`` for the
kinds of device a law drives.
"""

from saq_controller.laws.base import GAIN_SCALES, DamperCharacteristic, ForceSpec, Gain, Law, LawError
from saq_controller.laws.kinds import ACTIVE, CONTINUOUS, KINDS, ON_OFF, PASSIVE, VARIABLE, LawKind
from saq_controller.laws.registry import (LAWS, LawChoice, default_gains, describe_laws, format_laws, gain_table, law_class, make_law,
                                         gains_text, register_law, table_dampers, unregister_law)
from saq_controller.laws.thesis import OnOffType2, OnOffType2Star, OnOffType4, Passive, SkyHookType1, SpringCancelType3

__all__ = [
    "GAIN_SCALES", "DamperCharacteristic", "ForceSpec", "Gain", "Law", "LawError",
    "LawKind", "KINDS", "PASSIVE", "ON_OFF", "CONTINUOUS", "VARIABLE", "ACTIVE",
    "LAWS", "LawChoice", "describe_laws", "format_laws", "gain_table", "law_class", "make_law", "table_dampers",
    "register_law", "unregister_law", "default_gains", "gains_text",
    "Passive", "SkyHookType1", "OnOffType2", "OnOffType2Star", "SpringCancelType3", "OnOffType4",
]

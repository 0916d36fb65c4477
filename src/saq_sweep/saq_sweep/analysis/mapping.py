"""Topic mappings for ``saq report``: which bag topic and field holds each channel.

SAQ's own layout or any other, described by a small YAML (topic names, types, field
paths such as ``position[0]`` or ``linear_acceleration.z``, unit scales; see
``bags/rig_mapping.yaml``), plus the analysis settings a mapping may carry.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any
from saq_plant.shared.errors import SaqError


__all__ = ['Channel', 'ExcitationSpec', 'SegmentSpec', 'AnalysisSettings', 'TopicMapping', 'MappingError',
           'ReportError', 'REQUIRED_CHANNELS', 'OPTIONAL_CHANNELS']


class ReportError(SaqError):
    """The bag does not fit the mapping (topic, type or field missing)."""


class MappingError(SaqError):
    """A topic mapping (YAML) is malformed; the message names the key."""


# ---------------------------------------------------------------------------
# Topic mapping
# ---------------------------------------------------------------------------

_PATH_RE = re.compile(r'[A-Za-z_]\w*(\[\d+\])*(\.[A-Za-z_]\w*(\[\d+\])*)*\Z')


def _check_path(path: str, what: str) -> str:
    if not isinstance(path, str) or not _PATH_RE.match(path):
        raise MappingError(f'{what}: invalid field path {path!r} (expected e.g. '
                           "'data', 'position[0]', 'linear_acceleration.z')")
    return path


def _norm_type(msgtype: str, what: str) -> str:
    if not isinstance(msgtype, str) or msgtype.count('/') not in (1, 2):
        raise MappingError(f'{what}: invalid message type {msgtype!r} (expected pkg/msg/Name)')
    parts = msgtype.split('/')
    if len(parts) == 2:
        parts = [parts[0], 'msg', parts[1]]
    return '/'.join(parts)


@dataclass(frozen=True)
class Channel:
    """One numeric signal: ``field`` (dots and ``[i]``) of messages on ``topic``.

    ``stamp``: 'auto' (``header.stamp`` if the message has a header, else log
    time), 'header' or 'log'.  ``scale`` multiplies the value (unit conversion).
    """

    topic: str
    type: str
    field: str
    stamp: str = 'auto'
    scale: float = 1.0

    def __post_init__(self) -> None:
        _check_path(self.field, self.topic)
        if self.stamp not in ('auto', 'header', 'log'):
            raise MappingError(f"{self.topic}: stamp must be 'auto', 'header' or 'log', got {self.stamp!r}")
        object.__setattr__(self, 'type', _norm_type(self.type, self.topic))


@dataclass(frozen=True)
class ExcitationSpec:
    """Excitation topic: ω [rad/s], A [m] and (optional) segment index fields."""

    topic: str
    type: str
    omega_field: str
    amplitude_field: str
    index_field: str | None = None

    def __post_init__(self) -> None:
        _check_path(self.omega_field, self.topic)
        _check_path(self.amplitude_field, self.topic)
        if self.index_field is not None:
            _check_path(self.index_field, self.topic)
        object.__setattr__(self, 'type', _norm_type(self.type, self.topic))


@dataclass(frozen=True)
class SegmentSpec:
    """Segment markers: a string ``field`` holding the ``/saq/segment`` JSON."""

    topic: str
    type: str = 'std_msgs/msg/String'
    field: str = 'data'

    def __post_init__(self) -> None:
        _check_path(self.field, self.topic)
        object.__setattr__(self, 'type', _norm_type(self.type, self.topic))


@dataclass(frozen=True)
class AnalysisSettings:
    """Steady-state detection and rig segmentation parameters."""

    tol: float = 1e-3            # relative agreement of successive period peaks
    max_periods: int = 4         # trailing periods used at most (K)
    min_periods: int = 2         # periods needed for 'converged'
    freq_tol: float = 0.02       # rig segmentation: relative cycle-frequency tolerance
    min_cycles: int = 4          # rig segmentation: cycles needed for a segment
    hysteresis: float = 0.05     # rig segmentation: zero-crossing band, fraction of the amplitude
    harmonics: int = 10          # THD: harmonics 2..harmonics
    block: int = 10              # quasi-periodic test: periods per block (1 = off)
    block_tol: float = 2e-3      # quasi-periodic test: tolerance of successive block maxima

    def __post_init__(self) -> None:
        if not (self.tol > 0 and math.isfinite(self.tol)):
            raise MappingError(f'analysis.tol: must be > 0 (got {self.tol!r})')
        if self.min_periods < 1 or self.max_periods < self.min_periods:
            raise MappingError('analysis.max_periods/min_periods: need 1 <= min_periods <= max_periods '
                               f'(got {self.min_periods}, {self.max_periods})')
        if not (0 < self.freq_tol < 0.5):
            raise MappingError(f'analysis.freq_tol: must be in (0, 0.5) (got {self.freq_tol!r})')
        if self.min_cycles < 2:
            raise MappingError(f'analysis.min_cycles: must be >= 2 (got {self.min_cycles!r})')
        if not (0 <= self.hysteresis < 1):
            raise MappingError(f'analysis.hysteresis: must be in [0, 1) (got {self.hysteresis!r})')
        if self.harmonics < 2:
            raise MappingError(f'analysis.harmonics: must be >= 2 (got {self.harmonics!r})')
        if self.block < 1 or not (self.block_tol > 0):
            raise MappingError(f'analysis.block/block_tol: need block >= 1 and block_tol > 0 '
                               f'(got {self.block}, {self.block_tol})')


REQUIRED_CHANNELS = ('base_displacement', 'sprung_acceleration', 'suspension_deflection', 'tire_deflection')
OPTIONAL_CHANNELS = ('damper_mode', 'damper_force', 'relative_velocity')


@dataclass(frozen=True)
class TopicMapping:
    """Where the quantities of §3.2 live in a bag (topics, types, field paths)."""

    base_displacement: Channel       # x3 [m]
    sprung_acceleration: Channel     # x1'' [m/s^2]
    suspension_deflection: Channel   # x1 - x2 [m]
    tire_deflection: Channel         # x2 - x3 [m]
    damper_mode: Channel | None = None
    damper_force: Channel | None = None      # F_d [N]
    relative_velocity: Channel | None = None  # x1' - x2' [m/s]
    excitation: ExcitationSpec | None = None
    segment: SegmentSpec | None = None
    #: optional Float64MultiArray of window maxima (``saq_plant.shared.protocol.PERIOD_PEAKS_LABEL``:
    #: segment_index, window_index, acc_max, z_max, tire_max, ..., omega, amplitude), used
    #: only as the bag's own reference result, never for the computed numbers
    period_peaks: str | None = None
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)

    def channels(self) -> dict[str, Channel]:
        out = {name: getattr(self, name) for name in REQUIRED_CHANNELS + OPTIONAL_CHANNELS}
        return {k: v for k, v in out.items() if v is not None}

    @classmethod
    def saq_default(cls) -> TopicMapping:
        """The SAQ topic layout of :mod:`saq_plant.shared.protocol`."""
        from saq_plant.shared import protocol as proto

        js, ms = proto.TOPIC_JOINT_STATES, proto.TOPIC_MEASUREMENTS
        return cls(
            base_displacement=Channel(js, proto.JOINT_STATE, 'position[2]'),
            sprung_acceleration=Channel(proto.TOPIC_IMU, proto.IMU, 'linear_acceleration.z'),
            suspension_deflection=Channel(ms, proto.JOINT_STATE, 'position[0]'),
            tire_deflection=Channel(ms, proto.JOINT_STATE, 'position[1]'),
            relative_velocity=Channel(ms, proto.JOINT_STATE, 'position[2]'),
            damper_mode=Channel(proto.TOPIC_DAMPER_CMD, proto.FLOAT64_ARRAY, 'data[0]'),
            damper_force=Channel(js, proto.JOINT_STATE, 'effort[0]'),
            excitation=ExcitationSpec(proto.TOPIC_EXCITATION, proto.FLOAT64_ARRAY,
                                      'data[0]', 'data[1]', 'data[2]'),
            segment=SegmentSpec(proto.TOPIC_SEGMENT, proto.STRING, 'data'),
            period_peaks=proto.TOPIC_PERIOD_PEAKS,
        )

    @classmethod
    def from_yaml(cls, path: str | Path) -> TopicMapping:
        """Read a mapping file, e.g.::

            base_displacement: {topic: /rig/shaker, type: std_msgs/msg/Float64, field: data}
            sprung_acceleration: {topic: /rig/accel, type: std_msgs/msg/Float64, field: data, scale: 9.81}
            suspension_deflection: {topic: /rig/lvdt, type: std_msgs/msg/Float64MultiArray, field: 'data[0]'}
            tire_deflection: {topic: /rig/lvdt, type: std_msgs/msg/Float64MultiArray, field: 'data[1]'}
            damper_mode: {topic: /rig/mode, type: std_msgs/msg/Int32, field: data}          # optional
            excitation: {topic: /rig/exc, type: std_msgs/msg/Float64MultiArray,             # optional
                         omega_field: 'data[0]', amplitude_field: 'data[1]', index_field: 'data[2]'}
            segment: {topic: /saq/segment}                                                  # optional
            analysis: {tol: 1e-3, max_periods: 4}                                           # optional

        ``saq: true`` starts from :meth:`saq_default` and overrides its entries
        (``null`` removes an optional one).  Errors raise :class:`MappingError`
        naming the file and key.
        """
        import yaml

        p = Path(path)
        try:
            data = yaml.safe_load(p.read_text(encoding='utf-8'))
        except OSError as exc:
            raise MappingError(f'{p}: cannot read ({exc.strerror or exc})') from None
        except yaml.YAMLError as exc:
            raise MappingError(f'{p}: not valid YAML ({str(exc).splitlines()[0]})') from None
        try:
            return cls.from_dict(data)
        except MappingError as exc:
            raise MappingError(f'{p}: {exc}') from None

    @classmethod
    def from_dict(cls, data: Any) -> TopicMapping:
        if not isinstance(data, dict):
            raise MappingError('expected a mapping of quantity names to {topic, type, field}')
        allowed = set(REQUIRED_CHANNELS + OPTIONAL_CHANNELS) | {'excitation', 'segment', 'analysis', 'saq', 'period_peaks'}
        unknown = sorted(set(map(str, data)) - allowed)
        if unknown:
            raise MappingError(f'{unknown[0]}: unknown key (allowed: {", ".join(sorted(allowed))})')
        base = cls.saq_default() if data.get('saq') else None
        kw: dict[str, Any] = {}

        def build(key: str, ctor: Any, req: tuple[str, ...], opt: tuple[str, ...]) -> Any:
            entry = data[key]
            if entry is None:
                return None
            if not isinstance(entry, dict):
                raise MappingError(f'{key}: expected {{topic: ..., type: ..., ...}}, got {entry!r}')
            bad = sorted(set(entry) - set(req) - set(opt))
            if bad:
                raise MappingError(f'{key}.{bad[0]}: unknown key (allowed: {", ".join(req + opt)})')
            missing = [r for r in req if r not in entry]
            if missing:
                raise MappingError(f'{key}.{missing[0]}: missing')
            try:
                return ctor(**{k: (float(v) if k == 'scale' else v) for k, v in entry.items()})
            except MappingError as exc:
                raise MappingError(f'{key}: {exc}') from None
            except (TypeError, ValueError) as exc:
                raise MappingError(f'{key}: {exc}') from None

        for key in REQUIRED_CHANNELS + OPTIONAL_CHANNELS:
            if key in data:
                kw[key] = build(key, Channel, ('topic', 'type', 'field'), ('stamp', 'scale'))
        if 'excitation' in data:
            kw['excitation'] = build('excitation', ExcitationSpec,
                                     ('topic', 'type', 'omega_field', 'amplitude_field'), ('index_field',))
        if 'segment' in data:
            kw['segment'] = build('segment', SegmentSpec, ('topic',), ('type', 'field'))
        if 'period_peaks' in data:
            pp = data['period_peaks']
            if pp is not None and not (isinstance(pp, str) and pp.startswith('/')):
                raise MappingError(f'period_peaks: expected a topic name, got {pp!r}')
            kw['period_peaks'] = pp
        if 'analysis' in data and data['analysis'] is not None:
            a = data['analysis']
            if not isinstance(a, dict):
                raise MappingError('analysis: expected a mapping')
            names = {f.name: f.type for f in fields(AnalysisSettings)}
            bad = sorted(set(a) - set(names))
            if bad:
                raise MappingError(f'analysis.{bad[0]}: unknown key (allowed: {", ".join(names)})')
            try:
                vals = {k: (int(v) if names[k] == 'int' else float(v)) for k, v in a.items()}
            except (TypeError, ValueError) as exc:
                raise MappingError(f'analysis: {exc}') from None
            kw['analysis'] = AnalysisSettings(**vals)
        if base is not None:
            return replace(base, **kw)
        for key in REQUIRED_CHANNELS:
            if kw.get(key) is None:
                raise MappingError(f'{key}: missing (required: {", ".join(REQUIRED_CHANNELS)})')
        return cls(**kw)



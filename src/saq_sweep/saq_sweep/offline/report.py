"""Bags in, transmissibility out: offline analysis of recorded SAQ (or rig) bags.

No rclpy: bags are read with :class:`saq_sweep.bagio.BagReader` (rosbags).

Pipeline of :func:`analyze_bag`
===============================

1. **Read** only the topics named by the :class:`TopicMapping` (the SAQ layout of
   :mod:`saq_plant.protocol` by default, or any rig layout from a small YAML file)
   and build one time series per channel.  Sample times are ``header.stamp`` for
   stamped messages (sim time in SAQ bags) and the bag log time otherwise; log
   times of unstamped topics (markers, damper commands) are mapped onto the stamp
   clock through the (log time, stamp) pairs of a stamped topic, so a recording
   made on the wall clock still lines up with sim-time samples.
2. **Segment** by excitation frequency: from ``/saq/segment`` start/end markers if
   the bag has them, else from the ``/saq/excitation`` messages (a new segment at
   each change of segment index), else -- the rig case -- from the base
   displacement itself: upward zero crossings with hysteresis cut it into cycles
   (sliding one-cycle windows), consecutive cycles whose frequency agrees within
   ``freq_tol`` form a segment, and the segment's dominant frequency is refined by
   a least-squares sine fit (ω as a free parameter).
3. **Steady state** per segment: whole periods are laid back from the segment end;
   the peaks max|x1''|, max|x1 - x2|, max|x2 - x3| of each period are compared with
   those of the previous period; the steady part is the run of trailing periods
   whose successive peaks agree within ``tol`` (relative), at most ``max_periods``
   of them.  It is ``converged`` when that run has at least ``min_periods``.  As in
   the sweep node, a quasi-periodic response (sampled controller whose period does
   not divide 2π/ω: the peaks wander by O(ωΔt)) is also steady when the maxima over
   the last ``block`` periods and over the ``block`` before agree within
   ``block_tol``; the steady part is then the last block.
4. **Transmissibility** (§3.2, Fig. 3.2): ``T_acc = max|x1''|/(Aω)``,
   ``T_susp = max|x1-x2|/(Aω)``, ``T_tire = max|x2-x3|/(Aω)`` with each peak the
   largest of the per-period peaks of the steady part.  ω and A come from the excitation
   topic (or the segment marker) when present, otherwise from the sine fit
   ``x3 ≈ a sin ωt + b cos ωt + c`` (A = hypot(a, b)).
   *Inter-sample peaks*: the samples (1 kHz) miss the true maximum by up to
   ``1 - cos(ω Δt / 2)`` (2.8e-3 at 150 rad/s), so each peak is refined by the
   parabola through the largest |sample| and its two neighbours (vertex accepted
   only when the parabola is concave and its vertex lies between the neighbours,
   i.e. not at a switching kink); for a sampled sinusoid the remaining error is
   O((ωΔt)^4), below 1e-5 at 150 rad/s.
5. **Quality** per segment (:class:`SegmentQuality`): periods used/available,
   convergence flag, THD of x1'' (least-squares DFT at the harmonics of ω over
   the whole steady periods: sqrt(Σ_{k=2..10} |X_k|²) / |X_1|, harmonics above
   Nyquist left out), damper-mode switches per period, fitted amplitude, and --
   when the bag's ``/saq/segment`` "end" marker carries its own result
   (``T_acc``/``T_susp``/``T_tire``/``status``/``periods`` keys) -- that reference
   and the largest relative difference to it; without such keys, the last window
   of the plant's ``/saq/period_peaks`` (continuous maxima, graph engine) of that
   segment is the reference.  The numbers are always computed from the raw
   measurement topics; the reference is only compared.

A truncated bag (cut mid-file) is read as far as its complete chunks go; only
complete segments (an end marker, or a following segment, seen) are reported and
exactly one :class:`~saq_sweep.bagio.BagTruncatedWarning` "<bag> is truncated; N
complete segments reported" is issued.  A missing, empty or non-bag path raises
:class:`~saq_sweep.bagio.NotABagError`; a bag lacking a required topic or field
raises :class:`ReportError`.

Marker timing: markers are unstamped ``std_msgs`` messages, so their time is the
log time mapped as in step 1.  A ``/saq/segment`` JSON may carry ``"stamp_ns"``
(sim time, integer ns) which is then used instead.
"""

from __future__ import annotations

import dataclasses
import json
import math
import re
import warnings
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..bagio import BagReader, BagTruncatedWarning, NotABagError
from saq_plant.model.steady import Transmissibility

__all__ = [
    'AnalysisSettings', 'BagReport', 'Channel', 'ExcitationSpec', 'MappingError',
    'ReportError', 'SegmentHistory', 'SegmentQuality', 'SegmentSpec', 'TopicMapping',
    'analyze_bag', 'write_report', 'segments_csv', 'NotABagError',
]


class ReportError(ValueError):
    """The bag does not fit the mapping (topic, type or field missing)."""


class MappingError(ValueError):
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


_REQUIRED = ('base_displacement', 'sprung_acceleration', 'suspension_deflection', 'tire_deflection')
_OPTIONAL = ('damper_mode', 'damper_force', 'relative_velocity')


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
    #: optional Float64MultiArray of window maxima (``saq_plant.protocol.PERIOD_PEAKS_LABEL``:
    #: segment_index, window_index, acc_max, z_max, tire_max, ..., omega, amplitude), used
    #: only as the bag's own reference result, never for the computed numbers
    period_peaks: str | None = None
    analysis: AnalysisSettings = field(default_factory=AnalysisSettings)

    def channels(self) -> dict[str, Channel]:
        out = {name: getattr(self, name) for name in _REQUIRED + _OPTIONAL}
        return {k: v for k, v in out.items() if v is not None}

    @classmethod
    def saq_default(cls) -> TopicMapping:
        """The SAQ topic layout of :mod:`saq_plant.protocol`."""
        from saq_plant import protocol as proto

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
        allowed = set(_REQUIRED + _OPTIONAL) | {'excitation', 'segment', 'analysis', 'saq', 'period_peaks'}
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

        for key in _REQUIRED + _OPTIONAL:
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
        for key in _REQUIRED:
            if kw.get(key) is None:
                raise MappingError(f'{key}: missing (required: {", ".join(_REQUIRED)})')
        return cls(**kw)


# ---------------------------------------------------------------------------
# Results
# ---------------------------------------------------------------------------

@dataclass(frozen=True)
class SegmentQuality:
    """Per-segment result and quality figures (one row of ``segments.csv``)."""

    index: int
    omega_rad_s: float
    amplitude_m: float
    omega_source: str            # 'segment', 'excitation' or 'estimated'
    t_start_s: float             # segment bounds, s since the first sample
    t_end_s: float
    periods: int                 # whole periods used for T (steady part)
    periods_available: int       # whole periods in the segment
    converged: bool
    T_acc: float
    T_susp: float
    T_tire: float
    amplitude_fit_m: float = math.nan   # sine fit of x3 over the steady part
    thd_acc: float = math.nan           # harmonic distortion of x1''
    switches_per_period: float = math.nan
    marker_status: str = ''             # status of the bag's end marker ('' if none)
    reference: dict[str, Any] | None = None  # result carried by the bag's end marker
    reference_max_rel_diff: float = math.nan
    peak_source: str = 'samples'        # 'samples' or 'period_peaks' (recorded peak-hold windows)
    samples_T: tuple[float, float, float] = (math.nan, math.nan, math.nan)  # sample-based, if superseded

    @property
    def status(self) -> str:
        return 'converged' if self.converged else 'not_converged'


@dataclass(frozen=True)
class SegmentHistory:
    """Samples of the steady part of one segment (for Lissajous/time plots)."""

    index: int
    omega_rad_s: float
    t_s: np.ndarray
    x1ddot_m_s2: np.ndarray
    z_m: np.ndarray
    fd_N: np.ndarray | None


@dataclass
class BagReport:
    paths: tuple[Path, ...]
    label: str
    transmissibility: Transmissibility
    segments: list[SegmentQuality]
    message_counts: dict[str, int] = field(default_factory=dict)
    messages_read: int = 0
    truncated: bool = False
    notes: list[str] = field(default_factory=list)
    reference: Transmissibility | None = None
    histories: list[SegmentHistory] = field(default_factory=list, repr=False)
    settings: AnalysisSettings = field(default_factory=AnalysisSettings)

    @property
    def name(self) -> str:
        return ', '.join(str(p) for p in self.paths)


# ---------------------------------------------------------------------------
# Reading
# ---------------------------------------------------------------------------

class _TopicData:
    __slots__ = ('topic', 'channels', 'exprs', 'logs', 'rows', 'stamped', 'fn', 'string')

    def __init__(self, topic: str) -> None:
        self.topic = topic
        self.channels: list[tuple[str, str, float]] = []  # (name, field path, scale)
        self.exprs: list[str] = []
        self.logs: list[int] = []
        self.rows: list[tuple] = []
        self.stamped = False
        self.fn: Callable[[Any], tuple] | None = None
        self.string = False

    def compile(self, msg: Any, stamp_modes: set[str]) -> None:
        header = getattr(msg, 'header', None)
        has_stamp = header is not None and hasattr(header, 'stamp')
        if 'header' in stamp_modes and not has_stamp:
            raise ReportError(f'{self.topic}: stamp: header requested but the message has no header.stamp')
        self.stamped = has_stamp and 'log' not in stamp_modes
        exprs = ['m.header.stamp.sec', 'm.header.stamp.nanosec'] if self.stamped else []
        exprs += [f'm.{p}' for _name, p, _s in self.channels]
        for e in exprs:  # validate each path on the first message, naming the bad one
            try:
                eval(f'lambda m: {e}', {'__builtins__': {}})(msg)  # paths are regex-checked
            except (AttributeError, IndexError, TypeError, KeyError) as exc:
                raise ReportError(f'{self.topic}: field {e[2:]!r} not in {type(msg).__name__} message ({exc})') from None
        self.fn = eval(f'lambda m: ({", ".join(exprs)},)', {'__builtins__': {}})


def _read(paths: Sequence[Path], mapping: TopicMapping,
          progress: Callable[[int, int], None] | None) -> dict[str, Any]:
    """Read every mapped topic of ``paths`` (in order) into per-topic row lists."""
    chans = mapping.channels()
    wanted: dict[str, tuple[str, str]] = {}  # topic -> (type, role)
    for name, ch in chans.items():
        wanted.setdefault(ch.topic, (ch.type, name))
    if mapping.excitation is not None:
        wanted.setdefault(mapping.excitation.topic, (mapping.excitation.type, 'excitation'))
    if mapping.segment is not None:
        wanted.setdefault(mapping.segment.topic, (mapping.segment.type, 'segment'))
    if mapping.period_peaks is not None:
        wanted.setdefault(mapping.period_peaks, ('std_msgs/msg/Float64MultiArray', 'period_peaks'))

    counts: dict[str, int] = {}
    data: dict[str, _TopicData] = {}
    notes: list[str] = []
    state: dict[str, Any] = {'truncated': False, 'read': 0}
    readers: list[BagReader] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        _read_into(paths, readers, wanted, chans, mapping, data, counts, notes, progress, state)
    for w in caught:  # BagReader's truncation warning is replaced by analyze_bag's own
        if not issubclass(w.category, BagTruncatedWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
    return {'data': data, 'counts': counts, 'truncated': state['truncated'], 'notes': notes,
            'read': state['read']}


def _read_into(paths: Sequence[Path], readers: list[BagReader], wanted: dict[str, tuple[str, str]],
               chans: dict[str, Channel], mapping: TopicMapping, data: dict[str, _TopicData],
               counts: dict[str, int], notes: list[str],
               progress: Callable[[int, int], None] | None, state: dict[str, Any]) -> None:
    total_read = 0
    truncated = False
    try:
        for p in paths:
            readers.append(BagReader(p))
        topics_in: dict[str, str] = {}
        for r in readers:
            for t, ty in r.topics().items():
                topics_in.setdefault(t, ty)
                counts[t] = counts.get(t, 0) + r.count(t)
        present = {}
        for topic, (ty, role) in wanted.items():
            if topic not in topics_in:
                continue
            if topics_in[topic] != ty:
                raise ReportError(f'{paths[0]}: topic {topic} ({role}) has type {topics_in[topic]}, '
                                  f'mapping expects {ty}')
            present[topic] = ty
        for name in _REQUIRED:
            ch = chans[name]
            if ch.topic not in present:
                have = ', '.join(sorted(topics_in)) or 'no topics'
                raise ReportError(f'{paths[0]}: topic {ch.topic} ({name}) not in bag (bag has: {have})')
        for name in _OPTIONAL:
            ch = chans.get(name)
            if ch is not None and ch.topic not in present:
                notes.append(f'{name}: topic {ch.topic} not in bag, skipped')
        stamp_modes: dict[str, set[str]] = {}
        for name, ch in chans.items():
            if ch.topic not in present:
                continue
            td = data.setdefault(ch.topic, _TopicData(ch.topic))
            td.channels.append((name, ch.field, ch.scale))
            stamp_modes.setdefault(ch.topic, set()).add(ch.stamp)
        exc = mapping.excitation
        if exc is not None and exc.topic in present:
            td = data.setdefault(exc.topic, _TopicData(exc.topic))
            td.channels.append(('exc_omega', exc.omega_field, 1.0))
            td.channels.append(('exc_amplitude', exc.amplitude_field, 1.0))
            if exc.index_field:
                td.channels.append(('exc_index', exc.index_field, 1.0))
            stamp_modes.setdefault(exc.topic, set()).add('auto')
        pp = mapping.period_peaks
        if pp is not None and pp in present and pp not in data:
            td = data.setdefault(pp, _TopicData(pp))
            for j, name in ((0, 'pp_index'), (2, 'pp_acc'), (3, 'pp_z'), (4, 'pp_tire'), (5, 'pp_switches'),
                            (9, 'pp_omega'), (10, 'pp_amplitude')):
                td.channels.append((name, f'data[{j}]', 1.0))
            stamp_modes.setdefault(pp, set()).add('auto')
        seg = mapping.segment
        if seg is not None and seg.topic in present:
            if seg.topic in data:
                raise ReportError(f'{seg.topic}: segment topic also mapped as a numeric channel')
            td = data.setdefault(seg.topic, _TopicData(seg.topic))
            td.channels.append(('segment', seg.field, 1.0))
            td.string = True
            stamp_modes.setdefault(seg.topic, set()).add('auto')
        total = sum(counts.get(t, 0) for t in data)
        step = 16384
        for r in readers:
            dispatch: dict[str, tuple[Any, Any, Any]] = {}
            for topic, t, msg in r.messages(list(data)):
                d = dispatch.get(topic)
                if d is None:
                    td = data[topic]
                    if td.fn is None:
                        td.compile(msg, stamp_modes[topic])
                    d = dispatch[topic] = (td.logs.append, td.rows.append, td.fn)
                d[0](t)
                d[1](d[2](msg))
                total_read += 1
                if progress is not None and not total_read % step:
                    progress(total_read, total)
            truncated = truncated or r.truncated
        if progress is not None:
            progress(total_read, total)
    finally:
        for r in readers:
            r.close()
        state['truncated'] = truncated
        state['read'] = total_read


@dataclass
class _Series:
    t: np.ndarray
    v: np.ndarray


def _build_series(data: dict[str, _TopicData]) -> tuple[dict[str, _Series], list[tuple[float, str]], int]:
    """Channel name -> time series in seconds since the first sample; markers."""
    # reference pairs (log, stamp) from the first stamped topic with real stamps
    ref: tuple[np.ndarray, np.ndarray] | None = None
    stamps: dict[str, np.ndarray | None] = {}
    arrays: dict[str, np.ndarray] = {}
    for topic, td in data.items():
        logs = np.array(td.logs, dtype=np.int64)
        if td.string:
            stamps[topic] = None
            continue
        arr = np.array(td.rows, dtype=np.float64).reshape(len(td.rows), -1)
        if td.stamped and len(td.rows):
            st = np.array([(r[0], r[1]) for r in td.rows], dtype=np.int64)
            ns = st[:, 0] * 1_000_000_000 + st[:, 1]
            arr = arr[:, 2:]
            if np.all(ns == 0):
                ns = None  # unset stamps: use log time
            stamps[topic] = ns
            if ns is not None and ref is None:
                ref = (logs, ns)
        else:
            stamps[topic] = None
        arrays[topic] = arr
    if ref is not None:
        origin = int(min(int(s.min()) for s in stamps.values() if s is not None and len(s)))
        rl = ref[0].astype(np.int64)
        off = (ref[1] - rl).astype(np.float64)
        order = np.argsort(rl, kind='stable')
        rl_f = (rl[order] - rl[order][0]).astype(np.float64)
        off = off[order]

        def to_time(logs: np.ndarray) -> np.ndarray:
            x = (logs - rl[order][0]).astype(np.float64)
            o = np.interp(x, rl_f, off)
            return (x + (rl[order][0] - origin) + o) * 1e-9
    else:
        all_logs = [np.array(td.logs, dtype=np.int64) for td in data.values() if td.logs]
        origin = int(min(int(a.min()) for a in all_logs)) if all_logs else 0

        def to_time(logs: np.ndarray) -> np.ndarray:
            return (logs - origin).astype(np.float64) * 1e-9

    series: dict[str, _Series] = {}
    markers: list[tuple[float, str]] = []
    for topic, td in data.items():
        logs = np.array(td.logs, dtype=np.int64)
        if td.string:
            if td.stamped and td.rows:  # a stamped marker type: header time, text after it
                ns_m = np.array([r[0] * 1_000_000_000 + r[1] for r in td.rows], dtype=np.int64)
                ts = (ns_m - origin).astype(np.float64) * 1e-9
                markers.extend((float(t), str(r[2])) for t, r in zip(ts, td.rows))
            else:
                ts = to_time(logs) if len(logs) else np.zeros(0)
                markers.extend((float(t), str(r[0])) for t, r in zip(ts, td.rows))
            continue
        ns = stamps[topic]
        t = (ns - origin).astype(np.float64) * 1e-9 if ns is not None else to_time(logs)
        arr = arrays[topic]
        if len(t) > 1 and np.any(np.diff(t) < 0):
            order = np.argsort(t, kind='stable')
            t, arr = t[order], arr[order]
        for j, (name, _path, scale) in enumerate(td.channels):
            v = arr[:, j] if arr.size else np.zeros(0)
            series[name] = _Series(t, v * scale if scale != 1.0 else v)
    markers.sort(key=lambda m: m[0])
    return series, markers, origin


# ---------------------------------------------------------------------------
# Segmentation
# ---------------------------------------------------------------------------

@dataclass
class _Seg:
    index: int
    t0: float
    t1: float
    omega: float = math.nan
    amplitude: float = math.nan
    source: str = 'estimated'
    complete: bool = True
    marker_status: str = ''
    reference: dict[str, Any] | None = None
    criteria: dict[str, Any] | None = None  # the sweep's steady-state rule (start marker)


def _segments_from_markers(markers: list[tuple[float, str]], origin_ns: int,
                           t_last: float, truncated: bool) -> list[_Seg]:
    segs: list[_Seg] = []
    open_seg: _Seg | None = None
    for t, text in markers:
        try:
            ev = json.loads(text)
        except ValueError:
            continue
        if not isinstance(ev, dict) or ev.get('event') not in ('start', 'end'):
            continue
        if 'stamp_ns' in ev:  # sim time of the marker, if the publisher gives it
            t = (int(ev['stamp_ns']) - origin_ns) * 1e-9
        idx = int(ev.get('index', len(segs)))
        w = float(ev.get('omega_rad_s', math.nan))
        a = float(ev.get('amplitude_m', math.nan))
        if ev['event'] == 'start':
            if open_seg is not None:  # no end marker: ends where the next one starts
                open_seg.t1 = t
                open_seg.complete = True
                segs.append(open_seg)
            open_seg = _Seg(idx, t, math.inf, w, a, 'segment', complete=False)
            if isinstance(ev.get('criteria'), dict):
                open_seg.criteria = dict(ev['criteria'])
        else:
            if open_seg is None or open_seg.index != idx:
                if open_seg is not None:
                    open_seg.t1 = t
                    segs.append(open_seg)
                open_seg = _Seg(idx, -math.inf, t, w, a, 'segment')
            open_seg.t1 = t
            open_seg.complete = True
            open_seg.marker_status = str(ev.get('status', ''))
            refkeys = ('T_acc', 'T_susp', 'T_tire')
            if any(k in ev for k in refkeys):
                open_seg.reference = {k: ev.get(k) for k in refkeys + ('status', 'periods') if k in ev}
            if math.isfinite(w):
                open_seg.omega = w
            if math.isfinite(a):
                open_seg.amplitude = a
            segs.append(open_seg)
            open_seg = None
    if open_seg is not None:
        open_seg.t1 = t_last
        open_seg.complete = not truncated
        segs.append(open_seg)
    return segs


def _segments_from_excitation(series: dict[str, _Series], t_last: float, truncated: bool) -> list[_Seg]:
    s_w, s_a = series['exc_omega'], series['exc_amplitude']
    key = series['exc_index'].v if 'exc_index' in series else None
    n = len(s_w.t)
    if n == 0:
        return []
    if key is None:
        change = np.flatnonzero((np.diff(s_w.v) != 0) | (np.diff(s_a.v) != 0)) + 1
    else:
        change = np.flatnonzero(np.diff(key) != 0) + 1
    starts = np.concatenate([[0], change])
    segs = []
    for k, i0 in enumerate(starts):
        last = k == len(starts) - 1
        i1 = n - 1 if last else int(starts[k + 1]) - 1
        t1 = t_last if last else float(s_w.t[starts[k + 1]])
        idx = int(key[i0]) if key is not None else k
        segs.append(_Seg(idx, float(s_w.t[i0]), t1, float(s_w.v[i1]), float(s_a.v[i1]),
                         'excitation', complete=not (last and truncated)))
    return segs


def _upward_crossings(t: np.ndarray, y: np.ndarray, h: float) -> np.ndarray:
    """Times of upward zero crossings of ``y`` with a Schmitt band ±h."""
    if len(y) < 3:
        return np.zeros(0)
    state = np.full(len(y), np.nan)
    state[y > h] = 1.0
    state[y < -h] = 0.0
    idx = np.where(~np.isnan(state), np.arange(len(y)), 0)
    np.maximum.accumulate(idx, out=idx)
    filled = state[idx]
    filled[np.isnan(state) & (idx == 0) & np.isnan(state[0])] = np.nan
    rises = np.flatnonzero((filled[1:] == 1.0) & (filled[:-1] == 0.0)) + 1
    zc = np.flatnonzero((y[:-1] < 0) & (y[1:] >= 0))
    if len(zc) == 0 or len(rises) == 0:
        return np.zeros(0)
    k = np.searchsorted(zc, rises, side='right') - 1
    k = k[k >= 0]
    i = np.unique(zc[k])
    y0, y1 = y[i], y[i + 1]
    frac = -y0 / (y1 - y0)
    return t[i] + frac * (t[i + 1] - t[i])


def _fit_sine(t: np.ndarray, y: np.ndarray, w: float) -> tuple[float, float]:
    """Least-squares a sin(wt) + b cos(wt) + c: (amplitude, residual RMS)."""
    if len(t) < 4:
        return math.nan, math.nan
    tt = t - t[0]
    X = np.column_stack([np.sin(w * tt), np.cos(w * tt), np.ones_like(tt)])
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    return float(math.hypot(coef[0], coef[1])), float(np.sqrt(np.mean(r * r)))


def _refine_omega(t: np.ndarray, y: np.ndarray, w0: float) -> float:
    """Frequency of the best least-squares sine fit near ``w0``."""
    from scipy.optimize import minimize_scalar

    if len(t) < 8 or not math.isfinite(w0) or w0 <= 0:
        return w0
    span = float(t[-1] - t[0])
    dw = min(0.02 * w0, 4 * math.pi / max(span, 1e-9))  # within ~2 bins of the estimate
    res = minimize_scalar(lambda w: _fit_sine(t, y, w)[1], bounds=(w0 - dw, w0 + dw),
                          method='bounded', options={'xatol': w0 * 1e-10})
    return float(res.x) if res.success else w0


def _segments_estimated(series: dict[str, _Series], st: AnalysisSettings,
                        truncated: bool) -> list[_Seg]:
    x = series['base_displacement']
    if len(x.t) < 8:
        return []
    y = x.v - np.median(x.v)
    amp = float(np.percentile(np.abs(y), 99))
    if amp <= 0:
        return []
    tc = _upward_crossings(x.t, y, st.hysteresis * amp)
    if len(tc) < st.min_cycles + 1:
        return []
    per = np.diff(tc)
    groups: list[tuple[int, int]] = []  # cycle index ranges [i0, i1)
    i0 = 0
    for i in range(1, len(per) + 1):
        if i < len(per):
            ref = float(np.median(per[i0:i])) if i - i0 < 16 else float(np.median(per[i - 16:i]))
            if abs(per[i] - ref) <= st.freq_tol * ref:
                continue
        if i - i0 >= st.min_cycles:
            groups.append((i0, i))
        i0 = i
    segs = []
    for k, (a, b) in enumerate(groups):
        t0, t1 = float(tc[a]), float(tc[b])
        w0 = 2 * math.pi * (b - a) / (t1 - t0)
        lo, hi = np.searchsorted(x.t, [t0, t1])
        w = _refine_omega(x.t[lo:hi + 1], x.v[lo:hi + 1], w0)
        last = k == len(groups) - 1
        # a truncated bag may have cut the last cycle group short
        segs.append(_Seg(k, t0, t1, w, math.nan, 'estimated', complete=not (last and truncated)))
    return segs


# ---------------------------------------------------------------------------
# Steady state, peaks, quality
# ---------------------------------------------------------------------------

def _refined_peak(t: np.ndarray, a: np.ndarray, i: int) -> float:
    """Parabola through |samples| i-1, i, i+1 (vertex kept only inside, concave)."""
    y0 = a[i]
    if i <= 0 or i + 1 >= len(a):
        return float(y0)
    h1, h2 = t[i] - t[i - 1], t[i + 1] - t[i]
    if h1 <= 0 or h2 <= 0:
        return float(y0)
    d1, d2 = a[i - 1] - y0, a[i + 1] - y0
    c2 = (d2 / h2 + d1 / h1) / (h1 + h2)
    if c2 >= 0:
        return float(y0)
    c1 = d2 / h2 - c2 * h2
    s = -c1 / (2 * c2)
    if not (-h1 <= s <= h2):
        return float(y0)
    return float(y0 - c1 * c1 / (4 * c2))


def _period_peaks(s: _Series, edges: np.ndarray) -> np.ndarray:
    a = np.abs(s.v)
    bounds = np.searchsorted(s.t, edges, side='left')
    out = np.full(len(edges) - 1, np.nan)
    for k in range(len(edges) - 1):
        lo, hi = int(bounds[k]), int(bounds[k + 1])
        if hi - lo < 2:
            continue
        i = lo + int(np.argmax(a[lo:hi]))
        out[k] = _refined_peak(s.t, a, i)
    return out


def _thd(s: _Series, t0: float, t1: float, w: float, harmonics: int) -> float:
    lo, hi = np.searchsorted(s.t, [t0, t1])
    t, y = s.t[lo:hi], s.v[lo:hi]
    if len(t) < 8:
        return math.nan
    dt = float(np.median(np.diff(t)))
    nyq = math.pi / dt if dt > 0 else math.inf
    H = max(1, min(harmonics, int(nyq / w * 0.999)))
    tt = t - t0
    k = np.arange(1, H + 1)
    ph = np.outer(tt, k * w)
    X = np.column_stack([np.cos(ph), np.sin(ph), np.ones_like(tt)])
    if X.shape[1] >= len(t):
        return math.nan
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    mag = np.hypot(coef[:H], coef[H:2 * H])
    if mag[0] <= 0:
        return math.nan
    return float(np.sqrt(np.sum(mag[1:] ** 2)) / mag[0])


def _switches(s: _Series, t0: float, t1: float) -> int:
    lo, hi = np.searchsorted(s.t, [t0, t1])
    v = s.v[max(lo - 1, 0):hi]  # include the mode in force at t0
    return int(np.count_nonzero(np.diff(v) != 0)) if len(v) > 1 else 0


_QUANT = ('sprung_acceleration', 'suspension_deflection', 'tire_deflection')


def _analyze_segment(seg: _Seg, series: dict[str, _Series], st: AnalysisSettings,
                     ) -> tuple[SegmentQuality, SegmentHistory | None]:
    req = [series[n] for n in ('base_displacement',) + _QUANT]
    t0 = max(seg.t0, max(float(s.t[0]) if len(s.t) else math.inf for s in req))
    # samples strictly before the end marker / next segment
    t1 = min(seg.t1, min(float(s.t[-1]) if len(s.t) else -math.inf for s in req))
    if math.isfinite(seg.t1):
        for s in req:
            j = int(np.searchsorted(s.t, seg.t1, side='right'))
            if j > 0:
                t1 = min(t1, float(s.t[j - 1]))
    w = seg.omega
    x3 = series['base_displacement']
    nan = math.nan
    if not math.isfinite(w) or w <= 0:
        w = nan
    P = 2 * math.pi / w if math.isfinite(w) and w > 0 else nan
    n_avail = int(math.floor((t1 - t0) / P + 1e-9)) if math.isfinite(P) and t1 > t0 else 0
    base = dict(index=seg.index, omega_rad_s=float(w), amplitude_m=float(seg.amplitude),
                omega_source=seg.source, t_start_s=float(t0), t_end_s=float(t1),
                periods_available=n_avail, marker_status=seg.marker_status,
                reference=seg.reference)
    if n_avail < 1:
        return SegmentQuality(periods=0, converged=False, T_acc=nan, T_susp=nan, T_tire=nan,
                              **base), None
    n_look = min(n_avail, max(st.max_periods + 1, 2 * st.block if st.block > 1 else 0))
    edges = t1 - P * np.arange(n_look, -1, -1, dtype=float)
    peaks = np.column_stack([_period_peaks(series[q], edges) for q in _QUANT])  # (n_look, 3)

    def agree(a: np.ndarray, b: np.ndarray, tol: float) -> bool:
        rel = np.abs(a - b) / np.maximum(np.abs(a), 1e-300)
        return bool(np.all(np.isfinite(rel)) and float(rel.max()) < tol)

    run = 1
    for k in range(n_look - 1, 0, -1):
        if run >= st.max_periods or not agree(peaks[k], peaks[k - 1], st.tol):
            break
        run += 1
    converged = run >= st.min_periods and bool(np.all(np.isfinite(peaks[-1])))
    used = run if converged else min(n_look, st.max_periods)
    B = st.block
    if not converged and B > 1 and n_look >= 2 * B:
        # quasi-periodic response (sampled controller, period not a divisor of 2π/ω): the
        # per-period peaks wander; steady when successive block maxima agree (as the sweep node)
        if agree(np.max(peaks[-B:], axis=0), np.max(peaks[-2 * B:-B], axis=0), st.block_tol):
            converged, used = True, B
    ta = float(edges[-used - 1])
    pk = np.max(peaks[-used:], axis=0) if np.all(np.isfinite(peaks[-used:])) else np.nanmax(peaks[-used:], axis=0)
    lo, hi = np.searchsorted(x3.t, [ta, t1])
    a_fit, _ = _fit_sine(x3.t[lo:hi], x3.v[lo:hi], w)
    A = seg.amplitude if math.isfinite(seg.amplitude) and seg.amplitude > 0 else a_fit
    vin = A * w
    T = pk / vin if vin > 0 else np.full(3, nan)
    thd = _thd(series['sprung_acceleration'], ta, t1, w, st.harmonics)
    sw = nan
    if 'damper_mode' in series and len(series['damper_mode'].t):
        sw = _switches(series['damper_mode'], ta, t1) / used
    ref_diff = _reference_diff(seg.reference, T)
    base['amplitude_m'] = float(A)
    q = SegmentQuality(periods=int(used), converged=converged,
                       T_acc=float(T[0]), T_susp=float(T[1]), T_tire=float(T[2]),
                       amplitude_fit_m=float(a_fit), thd_acc=thd, switches_per_period=float(sw),
                       reference_max_rel_diff=float(ref_diff), **base)
    # one steady period for the plots
    tp = t1 - P
    acc, z = series['sprung_acceleration'], series['suspension_deflection']
    lo, hi = np.searchsorted(z.t, [tp, t1], side='left')
    tz = z.t[lo:hi + 1]
    fd = None
    if 'damper_force' in series and len(series['damper_force'].t):
        f = series['damper_force']
        fd = np.interp(tz, f.t, f.v)
    hist = SegmentHistory(seg.index, float(w), tz - tp, np.interp(tz, acc.t, acc.v), z.v[lo:hi + 1], fd)
    return q, hist


# ---------------------------------------------------------------------------
# Public entry points
# ---------------------------------------------------------------------------

def _reference_diff(reference: dict[str, Any] | None, T: Sequence[float]) -> float:
    """Largest relative difference of ``T`` (T_acc, T_susp, T_tire) to the bag's own result."""
    if not reference:
        return math.nan
    diffs = []
    for q, mine in zip(('T_acc', 'T_susp', 'T_tire'), T):
        r = reference.get(q)
        if isinstance(r, (int, float)) and math.isfinite(r) and r != 0:
            diffs.append(abs(mine - r) / abs(r))
    return max(diffs) if diffs else math.nan


def _with_window_result(q: SegmentQuality, s: _Seg, series: dict[str, Any]) -> SegmentQuality:
    """Prefer the recorded peak-hold windows (``/saq/period_peaks``) where the bag has them.

    The plant's per-period maxima are those of the continuous response (one-sided limits
    at switching instants, where x1'' jumps), which 1 kHz samples can miss; judged by the
    sweep's own rule (``saq_sweep.windows``, criteria from the segment's start marker),
    they reproduce the run's result.  The sample-based values stay in ``samples_T``.
    """
    if 'pp_index' not in series or not math.isfinite(s.omega) or not math.isfinite(s.amplitude):
        return q
    from ..windows import WindowCriteria, judge_windows

    sel = np.flatnonzero(series['pp_index'].v == s.index)
    if not len(sel):
        return q
    peaks = [np.array([series['pp_acc'].v[j], series['pp_z'].v[j], series['pp_tire'].v[j]]) for j in sel]
    switches = [float(series['pp_switches'].v[j]) for j in sel] if 'pp_switches' in series else []
    crit = WindowCriteria.from_mapping(s.criteria) if s.criteria else WindowCriteria()
    # The sweep decided on some window and moved on: judge the prefixes, first decision wins.
    judged = None
    for m in range(1, len(peaks) + 1):
        judged = judge_windows(peaks[:m], switches[:m], s.omega, s.amplitude, crit)
        if judged is not None:
            break
    if judged is None:
        return q
    return dataclasses.replace(
        q, T_acc=judged.T_acc, T_susp=judged.T_susp, T_tire=judged.T_tire, converged=judged.converged,
        periods=judged.periods, peak_source='period_peaks', samples_T=(q.T_acc, q.T_susp, q.T_tire),
        switches_per_period=judged.switches_per_period if math.isfinite(judged.switches_per_period)
        else q.switches_per_period,
        reference_max_rel_diff=_reference_diff(s.reference, (judged.T_acc, judged.T_susp, judged.T_tire)),
    )


def analyze_bag(path_or_paths: str | Path | Iterable[str | Path],
                mapping: TopicMapping | None = None, *,
                progress: Callable[[int, int], None] | None = None,
                label: str | None = None,
                settings: AnalysisSettings | None = None) -> BagReport:
    """Transmissibility and per-segment quality of one recording (see module doc).

    ``path_or_paths``: a bag (directory or .mcap) or several parts of one
    recording, read in order.  ``progress(done, total)`` is called every few
    thousand messages.  ``settings`` overrides ``mapping.analysis``.
    """
    if isinstance(path_or_paths, (str, Path)):
        paths = (Path(path_or_paths),)
    else:
        paths = tuple(Path(p) for p in path_or_paths)
    if not paths:
        raise NotABagError('no bag given')
    mapping = mapping if mapping is not None else TopicMapping.saq_default()
    st = settings if settings is not None else mapping.analysis
    raw = _read(paths, mapping, progress)
    series, markers, origin = _build_series(raw['data'])
    truncated = bool(raw['truncated'])
    req = [series[n] for n in _REQUIRED if n in series]
    t_last = min((float(s.t[-1]) for s in req if len(s.t)), default=0.0)
    notes = list(raw['notes'])
    if markers:
        segs = _segments_from_markers(markers, origin, t_last, truncated)
    elif 'exc_omega' in series:
        segs = _segments_from_excitation(series, t_last, truncated)
    else:
        segs = _segments_estimated(series, st, truncated)
    if 'exc_omega' in series and markers:  # ω, A from the excitation topic (primary)
        ew, ea = series['exc_omega'], series['exc_amplitude']
        ei = series['exc_index'].v if 'exc_index' in series else None
        for s in segs:
            if ei is not None:
                sel = np.flatnonzero(ei == s.index)
            else:
                sel = np.flatnonzero((ew.t >= s.t0 - 1e-3) & (ew.t <= s.t1))
            if len(sel):
                s.omega, s.amplitude, s.source = float(ew.v[sel[-1]]), float(ea.v[sel[-1]]), 'excitation'
    if 'pp_index' in series:
        pi = series['pp_index'].v
        for s in segs:
            sel = np.flatnonzero(pi == s.index)
            if s.reference is None and len(sel):
                j = sel[-1]
                vin = series['pp_amplitude'].v[j] * series['pp_omega'].v[j]
                if vin > 0:
                    s.reference = {'T_acc': float(series['pp_acc'].v[j] / vin),
                                   'T_susp': float(series['pp_z'].v[j] / vin),
                                   'T_tire': float(series['pp_tire'].v[j] / vin),
                                   'status': 'period_peaks', 'periods': int(len(sel))}
    dropped = [s for s in segs if not s.complete]
    segs = [s for s in segs if s.complete]
    if dropped and not truncated:
        notes.append(f'{len(dropped)} segment(s) without end marker left out')
    results: list[SegmentQuality] = []
    histories: list[SegmentHistory] = []
    for s in segs:
        q, h = _analyze_segment(s, series, st)
        q = _with_window_result(q, s, series)
        results.append(q)
        if h is not None:
            histories.append(h)
        if q.periods_available < st.min_periods:
            notes.append(f'segment {q.index}: only {q.periods_available} whole period(s)')
    lab = label if label is not None else (paths[0].name or str(paths[0]))
    if lab.endswith('.mcap'):
        lab = lab[:-5]
    nanv = math.nan
    trans = Transmissibility(
        omega_rad_s=np.array([q.omega_rad_s for q in results], dtype=float),
        T_acc=np.array([q.T_acc if q.converged else nanv for q in results], dtype=float),
        T_susp=np.array([q.T_susp if q.converged else nanv for q in results], dtype=float),
        T_tire=np.array([q.T_tire if q.converged else nanv for q in results], dtype=float),
        status=tuple(q.status for q in results),
        periods=np.array([q.periods for q in results], dtype=int),
        label=lab,
    )
    reference = None
    if results and all(q.reference for q in results):
        def rv(q: SegmentQuality, k: str) -> float:
            v = q.reference.get(k) if q.reference else None
            return float(v) if isinstance(v, (int, float)) else nanv

        reference = Transmissibility(
            omega_rad_s=trans.omega_rad_s.copy(),
            T_acc=np.array([rv(q, 'T_acc') for q in results]),
            T_susp=np.array([rv(q, 'T_susp') for q in results]),
            T_tire=np.array([rv(q, 'T_tire') for q in results]),
            status=tuple(str((q.reference or {}).get('status', '')) for q in results),
            periods=np.array([int(rv(q, 'periods')) if math.isfinite(rv(q, 'periods')) else 0
                              for q in results], dtype=int),
            label=f'{lab} (bag reference)',
        )
    report = BagReport(paths=paths, label=lab, transmissibility=trans, segments=results,
                       message_counts=dict(sorted(raw['counts'].items())), messages_read=raw['read'],
                       truncated=truncated, notes=notes, reference=reference,
                       histories=histories, settings=st)
    if truncated:
        warnings.warn(f'{report.name} is truncated; {len(results)} complete segments reported',
                      BagTruncatedWarning, stacklevel=2)
    return report


SEGMENTS_HEADER = ('index,omega_rad_s,amplitude_m,omega_source,t_start_s,t_end_s,periods,'
                   'periods_available,status,T_acc,T_susp,T_tire,amplitude_fit_m,thd_acc,'
                   'switches_per_period,marker_status,ref_T_acc,ref_T_susp,ref_T_tire,ref_status,'
                   'ref_max_rel_diff,peak_source,samples_T_acc,samples_T_susp,samples_T_tire')


def segments_csv(report: BagReport) -> str:
    """``segments.csv``: one row per segment (values even when not converged)."""
    def f(v: Any) -> str:
        if v is None:
            return ''
        if isinstance(v, bool):
            return str(int(v))
        if isinstance(v, (int, np.integer)):
            return str(int(v))
        if isinstance(v, (float, np.floating)):
            return repr(float(v)) if math.isfinite(v) else ''
        return str(v).replace(',', ';')

    lines = [SEGMENTS_HEADER]
    for q in report.segments:
        r = q.reference or {}
        row = [q.index, q.omega_rad_s, q.amplitude_m, q.omega_source, q.t_start_s, q.t_end_s,
               q.periods, q.periods_available, q.status, q.T_acc, q.T_susp, q.T_tire,
               q.amplitude_fit_m, q.thd_acc, q.switches_per_period, q.marker_status,
               r.get('T_acc'), r.get('T_susp'), r.get('T_tire'), r.get('status'),
               q.reference_max_rel_diff, q.peak_source, *q.samples_T]
        lines.append(','.join(f(v) for v in row))
    return '\n'.join(lines) + '\n'


def _summary_yaml(report: BagReport) -> str:
    import yaml

    def num(v: float) -> float | None:
        return float(v) if math.isfinite(v) else None

    doc = {
        'command': 'saq report',
        'bags': [str(p) for p in report.paths],
        'label': report.label,
        'truncated': report.truncated,
        'segments': len(report.segments),
        'converged': sum(1 for q in report.segments if q.converged),
        'messages_read': report.messages_read,
        'message_counts': report.message_counts,
        'settings': {f.name: getattr(report.settings, f.name) for f in fields(report.settings)},
        'notes': report.notes,
    }
    if report.reference is not None:
        diffs = [q.reference_max_rel_diff for q in report.segments if math.isfinite(q.reference_max_rel_diff)]
        doc['reference_max_rel_diff'] = num(max(diffs)) if diffs else None
    return yaml.safe_dump(doc, sort_keys=False)


def write_report(report: BagReport, out_dir: str | Path, *, lissajous: bool = True) -> list[Path]:
    """Write ``transmissibility.csv`` (saq sweep format), ``segments.csv``,
    ``report.yaml``, ``transmissibility.png`` and (with damper force) one
    ``lissajous_<index>.png`` per segment into ``out_dir``, each atomically."""
    from saq_plant.atomic import write_atomic
    from ..plotting import plot_transmissibility

    out = Path(out_dir)
    written = []
    files = {'transmissibility.csv': report.transmissibility.to_csv(),
             'segments.csv': segments_csv(report),
             'report.yaml': _summary_yaml(report)}
    if report.reference is not None:
        files['reference_transmissibility.csv'] = report.reference.to_csv()
    for name, text in files.items():
        write_atomic(out / name, text)
        written.append(out / name)
    written.append(plot_transmissibility([report.transmissibility], out / 'transmissibility.png',
                                         title=report.label))
    if lissajous:
        from .history_plots import plot_lissajous

        for h in report.histories:
            if h.fd_N is not None and len(h.z_m) > 2:
                written.append(plot_lissajous(
                    h.z_m, h.fd_N, out / f'lissajous_{h.index}.png',
                    f'{report.label}: segment {h.index}, ω = {h.omega_rad_s:.4g} rad/s'))
    return written

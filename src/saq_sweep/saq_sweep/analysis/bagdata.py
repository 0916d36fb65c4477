"""Reading the mapped channels of one or more bags into time series (``saq report``)."""

from __future__ import annotations

import warnings
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from saq_sweep.io.bags import BagReader, BagTruncatedWarning
from saq_sweep.analysis.mapping import OPTIONAL_CHANNELS, REQUIRED_CHANNELS, Channel, ReportError, TopicMapping

__all__ = ['Series', 'read_bags', 'build_series']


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


def wanted_topics(mapping: TopicMapping) -> dict[str, tuple[str, str]]:
    """The topics ``read_bags`` reads under ``mapping``: topic -> (type, role).  Every
    other topic of a bag (e.g. /clock) is skipped."""
    wanted: dict[str, tuple[str, str]] = {}
    for name, ch in mapping.channels().items():
        wanted.setdefault(ch.topic, (ch.type, name))
    if mapping.excitation is not None:
        wanted.setdefault(mapping.excitation.topic, (mapping.excitation.type, 'excitation'))
    if mapping.segment is not None:
        wanted.setdefault(mapping.segment.topic, (mapping.segment.type, 'segment'))
    if mapping.period_peaks is not None:
        wanted.setdefault(mapping.period_peaks, ('std_msgs/msg/Float64MultiArray', 'period_peaks'))
    return wanted


def read_bags(paths: Sequence[Path], mapping: TopicMapping,
          progress: Callable[[int, int], None] | None) -> dict[str, Any]:
    """Read every mapped topic of ``paths`` (in order) into per-topic row lists."""
    chans = mapping.channels()
    wanted = wanted_topics(mapping)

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
        for name in REQUIRED_CHANNELS:
            ch = chans[name]
            if ch.topic not in present:
                have = ', '.join(sorted(topics_in)) or 'no topics'
                raise ReportError(f'{paths[0]}: topic {ch.topic} ({name}) not in bag (bag has: {have})')
        for name in OPTIONAL_CHANNELS:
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
class Series:
    t: np.ndarray
    v: np.ndarray


def build_series(data: dict[str, _TopicData]) -> tuple[dict[str, Series], list[tuple[float, str]], int]:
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
        if not td.rows:  # a topic without messages (a recording killed early)
            arrays[topic] = np.zeros((0, len(td.channels)))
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

    series: dict[str, Series] = {}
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
            series[name] = Series(t, v * scale if scale != 1.0 else v)
    markers.sort(key=lambda m: m[0])
    return series, markers, origin



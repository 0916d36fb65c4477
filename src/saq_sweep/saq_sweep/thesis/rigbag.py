"""SYNTHETIC shaker-rig bags: SAQ's own plant model recorded the way a rig DAQ would.

:func:`generate_rig_bag` simulates the laboratory rig of Rengarajan (1991) §4.2 --
Table 4.1 masses and springs, the 8.6 N linear-guide dry friction of §4.4
(Eqs. 5.1-5.4), the Nissan 300ZX damper of Table A.4, a shaker at 12.7 mm
peak-to-peak -- and writes rosbag2 (MCAP) bags that contain **only raw sensor
channels** (no simulator-internal truth, no segment markers, no excitation
parameters): the rig layout that ``saq report --mapping bags/rig_mapping.yaml``
reads, segmenting by the shaker displacement itself.

The data are SYNTHETIC.  Every bag says so: the ``/rig/info`` JSON message at
t = 0 (``"synthetic": true``), the rosbag2 ``custom_data`` of ``metadata.yaml``
(``synthetic: 'true'``) and the bag names (``synthetic_<run>``).

Model of the measurement chain
==============================

* **Plant**: :class:`saq_plant.model.stepper.PlantStepper` at the control period
  (1 kHz), exact within each period under the held damper setting, with
  ``preset('rig').with_friction(8.6)``.
* **Shaker**: x3 = A sin θ(t), A = 6.35 mm (12.7 mm p-p).  Each frequency is held
  for ``settle`` + ``record_periods`` whole periods; the frequency changes at an
  upward zero crossing with the phase carried on (displacement continuous).
* **Sensors** (sampled at every 1 kHz control tick, white Gaussian noise, seeded):
  shaker LVDT (x3), accelerometer on the sprung mass (x1''), suspension LVDT
  (x1 - x2), tire LVDT (x2 - x3), LVT (x1' - x2'), damper load cell (F_d).
  Noise levels are :class:`NoiseLevels` (defaults: 20 µm, 0.02 m/s², 20 µm,
  20 µm, 1 mm/s, 2 N RMS).
* **DAQ**: the recorded channels are the same noisy readings decimated to a
  per-frequency rate (``samples_per_period`` per excitation period, rounded up to
  a divisor of 1 kHz, between ``min_rate_hz`` and ``max_rate_hz``), the way a rig
  operator sets the A/D rate per test; this keeps the bags small.
* **Controller** (type 4, Eq. 2.12): at 1 kHz on the *noisy* LVDT/LVT readings,
  firm when Φ = -z·vr > 0, else soft (``saq_controller.laws``).  The command is
  recorded on ``/rig/damper/command`` at each change.
* **Damper actuator**: a commanded setting takes effect ``switch_time_s``
  (180 ms) after the command; a command arriving while a switch is under way
  waits until it has finished (then, if it still differs from the setting in
  force, the next switch starts).  ``/rig/damper/mode`` records the setting in
  force at each change (0 soft, 1 firm, 2 normal).

Topics (all ``std_msgs``, unstamped: sample time = bag log time, ns from t = 0)::

    /rig/info                    String   JSON metadata (once, t = 0)
    /rig/shaker/displacement     Float64  x3 [m]
    /rig/accel/sprung            Float64  x1'' [m/s^2]
    /rig/lvdt/suspension         Float64  x1 - x2 [m]
    /rig/lvdt/tire               Float64  x2 - x3 [m]
    /rig/lvt/relative_velocity   Float64  x1' - x2' [m/s]
    /rig/damper/force            Float64  F_d [N] (load cell)
    /rig/damper/command          Int32    commanded setting (on change)
    /rig/damper/mode             Int32    setting in force (on change)

Deterministic: the same arguments and ``seed`` give byte-identical message
payloads (noise from ``numpy.random.default_rng([seed, run index])``).
"""

from __future__ import annotations

import json
import math
import os
import shutil
import struct
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from saq_plant.shared.protocol import MODE_OF_SETTING
from saq_plant.shared.protocol import CONTROL_RATE_HZ

from saq_plant.model.params import hardware_profile

__all__ = [
    'MODE_CODES', 'NoiseLevels', 'RigRun', 'DEFAULT_RUNS', 'PASSIVE_FREQUENCIES_HZ',
    'TYPE4_FREQUENCIES_HZ', 'TOPICS', 'RigBagSummary', 'generate_rig_bag', 'sample_rate_hz',
]

#: The rig of §4.2: 180 ms damper switching, 8.6 N guide friction (Eq. 5.1).
RIG = hardware_profile('rig')
#: Damper setting codes on /rig/damper/mode and /rig/damper/command: the mode codes of
#: ``/saq/damper_cmd`` (``saq_plant.shared.protocol.MODE_OF_SETTING``: soft 0, firm 1, normal 2).
MODE_CODES = MODE_OF_SETTING

TOPIC_INFO = '/rig/info'
TOPIC_SHAKER = '/rig/shaker/displacement'
TOPIC_ACCEL = '/rig/accel/sprung'
TOPIC_LVDT_SUSP = '/rig/lvdt/suspension'
TOPIC_LVDT_TIRE = '/rig/lvdt/tire'
TOPIC_LVT = '/rig/lvt/relative_velocity'
TOPIC_FORCE = '/rig/damper/force'
TOPIC_COMMAND = '/rig/damper/command'
TOPIC_MODE = '/rig/damper/mode'

FLOAT64 = 'std_msgs/msg/Float64'
INT32 = 'std_msgs/msg/Int32'
STRING = 'std_msgs/msg/String'

#: topic -> (message type, quantity, unit)
TOPICS: dict[str, tuple[str, str, str]] = {
    TOPIC_INFO: (STRING, 'JSON metadata (synthetic: true, parameters, seed, noise, schedule)', ''),
    TOPIC_SHAKER: (FLOAT64, 'base (shaker) displacement x3, LVDT', 'm'),
    TOPIC_ACCEL: (FLOAT64, "sprung-mass acceleration x1'', accelerometer", 'm/s^2'),
    TOPIC_LVDT_SUSP: (FLOAT64, 'suspension deflection x1 - x2, LVDT', 'm'),
    TOPIC_LVDT_TIRE: (FLOAT64, 'tire deflection x2 - x3, LVDT', 'm'),
    TOPIC_LVT: (FLOAT64, "relative velocity x1' - x2', LVT", 'm/s'),
    TOPIC_FORCE: (FLOAT64, 'damper force F_d, load cell', 'N'),
    TOPIC_COMMAND: (INT32, 'commanded damper setting (0 soft, 1 firm, 2 normal), on change', ''),
    TOPIC_MODE: (INT32, 'damper setting in force (0 soft, 1 firm, 2 normal), on change', ''),
}

_SENSOR_TOPICS = (TOPIC_SHAKER, TOPIC_ACCEL, TOPIC_LVDT_SUSP, TOPIC_LVDT_TIRE, TOPIC_LVT, TOPIC_FORCE)

#: §4.4: passive settings tested 0.1-10 Hz (1.28 Hz near the body resonance).
PASSIVE_FREQUENCIES_HZ = (0.1, 0.2, 0.5, 1.0, 1.28, 1.5, 2.0, 3.0, 5.0, 7.0, 10.0)
#: §4.4: type 4 tested up to 1.8 Hz (180 ms switching); 2.2 and 3 Hz show the limit.
TYPE4_FREQUENCIES_HZ = (0.1, 0.2, 0.5, 0.8, 1.0, 1.28, 1.5, 1.8, 2.2, 3.0)

#: CDR encapsulation header (little endian); std_msgs Float64/Int32 are this + the value.
_CDR_LE = b'\x00\x01\x00\x00'

_RATES_HZ = (20, 25, 40, 50, 100, 125, 200, 250, 500, 1000)  # divisors of the 1 kHz control rate


@dataclass(frozen=True)
class NoiseLevels:
    """RMS of the white Gaussian sensor noise, per 1 kHz reading."""

    shaker_m: float = 20e-6         # shaker LVDT
    accel_m_s2: float = 0.02        # accelerometer
    lvdt_m: float = 20e-6           # suspension and tire LVDTs
    lvt_m_s: float = 1e-3           # LVT
    force_N: float = 2.0            # load cell

    def __post_init__(self) -> None:
        for k, v in asdict(self).items():
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f'noise.{k}: must be >= 0 (got {v!r})')


@dataclass(frozen=True)
class RigRun:
    """One damper configuration swept over ``frequencies_hz``: one bag."""

    name: str
    law: str                        # 'passive' or 'type4'
    frequencies_hz: tuple[float, ...]
    setting: str = 'firm'           # passive: Table A.4 setting
    on: str = 'firm'                # type4: setting when Φ > 0
    off: str = 'soft'               # type4: setting when Φ <= 0

    def __post_init__(self) -> None:
        if self.law not in ('passive', 'type4'):
            raise ValueError(f'run {self.name}: law must be passive or type4 (got {self.law!r})')
        for s in (self.setting, self.on, self.off):
            if s not in MODE_CODES:
                raise ValueError(f'run {self.name}: unknown damper setting {s!r}')
        if not self.frequencies_hz or any(not (math.isfinite(f) and f > 0) for f in self.frequencies_hz):
            raise ValueError(f'run {self.name}: frequencies must be > 0 Hz')

    @property
    def bag_name(self) -> str:
        return f'synthetic_{self.name}'


DEFAULT_RUNS: tuple[RigRun, ...] = (
    RigRun('passive_firm', 'passive', PASSIVE_FREQUENCIES_HZ, setting='firm'),
    RigRun('passive_normal', 'passive', PASSIVE_FREQUENCIES_HZ, setting='normal'),
    RigRun('passive_soft', 'passive', PASSIVE_FREQUENCIES_HZ, setting='soft'),
    RigRun('type4_firm_soft', 'type4', TYPE4_FREQUENCIES_HZ, on='firm', off='soft'),
)


@dataclass
class RigBagSummary:
    """What :func:`generate_rig_bag` wrote."""

    path: Path
    bags: list[Path] = field(default_factory=list)
    message_counts: dict[str, dict[str, int]] = field(default_factory=dict)
    duration_s: dict[str, float] = field(default_factory=dict)
    size_bytes: int = 0


def sample_rate_hz(f_hz: float, samples_per_period: int, min_rate_hz: float, max_rate_hz: float) -> int:
    """DAQ rate for a test at ``f_hz``: a divisor of 1 kHz, >= samples_per_period·f."""
    want = min(max(samples_per_period * f_hz, min_rate_hz), max_rate_hz)
    for r in _RATES_HZ:
        if r >= want - 1e-9:
            return r
    return _RATES_HZ[-1]


def _saq_version() -> str:
    try:
        from importlib import metadata

        return metadata.version('saq_sweep')
    except Exception:  # noqa: BLE001 - not installed: the source tree's version
        from saq_sweep import __version__

        return __version__


class _Actuator:
    """Damper valve with a switching time: a command takes effect ``delay`` ticks later."""

    def __init__(self, mode: str, delay_ticks: int) -> None:
        self.mode = mode
        self.delay = delay_ticks
        self.target: str | None = None
        self.done_at = 0

    def tick(self, k: int, command: str) -> bool:
        """Advance to tick ``k`` with the latest ``command``; True when the mode changed."""
        changed = False
        if self.target is not None and k >= self.done_at:
            changed = self.target != self.mode
            self.mode, self.target = self.target, None
        if self.target is None and command != self.mode:
            if self.delay <= 0:
                self.mode, changed = command, True
            else:
                self.target, self.done_at = command, k + self.delay
        return changed


class _Writer:
    """rosbag2 v9 MCAP bag (zstd chunks) written in ``.<name>.partial`` and renamed."""

    def __init__(self, path: Path, custom: dict[str, str]) -> None:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.rosbag2.enums import CompressionFormat, CompressionMode

        from saq_sweep.io.bags import BagExistsError, jazzy_typestore

        self.path = path
        if path.exists():
            raise BagExistsError(f'{path} exists already, not overwriting')
        self.partial = path.with_name(f'.{path.name}.partial')
        if self.partial.exists():
            shutil.rmtree(self.partial)
        self.partial.mkdir(parents=True)
        self.inner = self.partial / f'{path.name}_0'
        self.typestore = jazzy_typestore()
        self.w = Writer(self.inner, version=9, storage_plugin=StoragePlugin.MCAP)
        self.w.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        for k, v in custom.items():
            self.w.set_custom_data(k, v)
        self.w.open()
        self.conns: dict[str, Any] = {}
        self.msgs: dict[str, Any] = {}
        self.counts: dict[str, int] = {}
        for topic, (ty, _q, _u) in TOPICS.items():
            self.conns[topic] = self.w.add_connection(topic, ty, typestore=self.typestore)
            self.msgs[topic] = self.typestore.types[ty]
            self.counts[topic] = 0

    def write_f64(self, topic: str, t_ns: int, value: float) -> None:
        self.w.write(self.conns[topic], t_ns, _CDR_LE + struct.pack('<d', value))
        self.counts[topic] += 1

    def write_i32(self, topic: str, t_ns: int, value: int) -> None:
        self.w.write(self.conns[topic], t_ns, _CDR_LE + struct.pack('<i', value))
        self.counts[topic] += 1

    def write_string(self, topic: str, t_ns: int, text: str) -> None:
        msg = self.msgs[topic](data=text)
        self.w.write(self.conns[topic], t_ns, bytes(self.typestore.serialize_cdr(msg, STRING)))
        self.counts[topic] += 1

    def close(self) -> None:
        self.w.close()
        os.rename(self.inner, self.path)
        self.partial.rmdir()

    def abort(self) -> None:
        try:
            self.w.close()
        except Exception:  # noqa: BLE001
            pass
        shutil.rmtree(self.partial, ignore_errors=True)


def _simulate_run(writer: _Writer, run: RigRun, run_index: int, *, seed: int, params: Any,
                  amplitude_m: float, control_rate_hz: float, switch_time_s: float,
                  noise: NoiseLevels, settle_s: float, settle_periods: int, record_periods: int,
                  samples_per_period: int, min_rate_hz: float, max_rate_hz: float,
                  info: dict[str, Any]) -> float:
    from saq_controller.laws import make_law
    from saq_plant.model.dampers import damper_model
    from saq_plant.model.engine import S, V1, V2, X1, X2
    from saq_plant.model.stepper import DamperCommand, PlantStepper

    dt = 1.0 / control_rate_hz
    dt_ns = int(round(dt * 1e9))
    ticks_per_s = int(round(control_rate_hz))
    rng = np.random.default_rng([int(seed), int(run_index)])
    stepper = PlantStepper(params, dt)
    y = stepper.initial_state()
    law = None
    if run.law == 'type4':
        law = make_law('type4', omega1_rad_s=params.omega1_rad_s, m1_kg=params.m1_kg,
                       dampers={'damper_on': damper_model(run.on), 'damper_off': damper_model(run.off)})
        initial = run.off
    else:
        initial = run.setting
    actuator = _Actuator(initial, int(round(switch_time_s * control_rate_hz)))
    commands = {s: DamperCommand('setting', setting=s) for s in MODE_CODES}
    sig = np.array([noise.shaker_m, noise.accel_m_s2, noise.lvdt_m, noise.lvdt_m, noise.lvt_m_s, noise.force_N])

    schedule = []
    k = 0  # global tick
    theta_periods = 0.0
    last_acc, last_force = 0.0, 0.0
    command = initial
    writer.write_i32(TOPIC_COMMAND, 0, MODE_CODES[command])
    writer.write_i32(TOPIC_MODE, 0, MODE_CODES[actuator.mode])
    seg_plan = []
    k_plan = 0
    for f in run.frequencies_hz:
        n_settle = max(int(settle_periods), int(math.ceil(settle_s * f)))
        n_total = n_settle + int(record_periods)
        rate = sample_rate_hz(f, samples_per_period, min_rate_hz, max_rate_hz)
        n_ticks = int(math.ceil(n_total / f * control_rate_hz - 1e-9))
        seg_plan.append((f, n_total, rate, n_ticks))
        schedule.append({'frequency_hz': f, 'omega_rad_s': 2 * math.pi * f, 'settle_periods': n_settle,
                         'recorded_periods': int(record_periods), 'sample_rate_hz': rate,
                         't_start_s': round(k_plan * dt, 9), 't_end_s': round((k_plan + n_ticks) * dt, 9)})
        k_plan += n_ticks
    info = dict(info, schedule=schedule)
    writer.write_string(TOPIC_INFO, 0, json.dumps(info, sort_keys=True))

    for f, _n_total, rate, n_ticks in seg_plan:
        w = 2 * math.pi * f
        stepper.set_excitation(w, amplitude_m)
        # phase carried on (x3 continuous): y[S], y[C] keep their values; a held frequency
        # ends within one tick after its last upward zero crossing
        decim = ticks_per_s // rate
        eps = rng.standard_normal((n_ticks, 6)) * sig
        for j in range(n_ticks):
            x3 = amplitude_m * y[S]
            z = y[X1] - y[X2]
            vr = y[V1] - y[V2]
            e = eps[j]
            z_m = z + e[2]
            vr_m = vr + e[4]
            t_ns = k * dt_ns
            if law is not None:
                new = run.on if law.is_on({'z': z_m, 'vr': vr_m, 'v1': 0.0}) else run.off
                if new != command:
                    command = new
                    writer.write_i32(TOPIC_COMMAND, t_ns, MODE_CODES[command])
            if actuator.tick(k, command):
                writer.write_i32(TOPIC_MODE, t_ns, MODE_CODES[actuator.mode])
            if j % decim == 0:
                writer.write_f64(TOPIC_SHAKER, t_ns, x3 + e[0])
                writer.write_f64(TOPIC_ACCEL, t_ns, last_acc + e[1])
                writer.write_f64(TOPIC_LVDT_SUSP, t_ns, z_m)
                writer.write_f64(TOPIC_LVDT_TIRE, t_ns, y[X2] - x3 + e[3])
                writer.write_f64(TOPIC_LVT, t_ns, vr_m)
                writer.write_f64(TOPIC_FORCE, t_ns, last_force + e[5])
            out = stepper.step(y, commands[actuator.mode])
            y = out.y
            last_acc, last_force = out.x1ddot_m_s2, out.damper_force_N
            k += 1
    return k * dt


def generate_rig_bag(path: str | os.PathLike[str], *, seed: int = 0,
                     runs: Sequence[RigRun] = DEFAULT_RUNS,
                     amplitude_m: float = 6.35e-3,
                     friction_N: float = RIG.guide_friction_N,
                     control_rate_hz: float = CONTROL_RATE_HZ,
                     switch_time_s: float = RIG.switch_time_s,
                     noise: NoiseLevels = NoiseLevels(),
                     settle_s: float = 1.0,
                     settle_periods: int = 2,
                     record_periods: int = 4,
                     samples_per_period: int = 50,
                     min_rate_hz: float = 20.0,
                     max_rate_hz: float = 500.0) -> RigBagSummary:
    """Write one SYNTHETIC rig bag per run into the folder ``path`` (plus SYNTHETIC.md).

    ``path`` must not exist or be empty.  Each frequency is held for
    ``max(settle_periods, ceil(settle_s·f))`` settling periods and then
    ``record_periods`` more (all recorded: a DAQ records continuously).
    Returns a :class:`RigBagSummary`.
    """
    from saq_plant.model.params import preset

    out = Path(path)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise FileExistsError(f'{out} exists and is not an empty folder (not overwriting)')
    if not (math.isfinite(amplitude_m) and amplitude_m > 0):
        raise ValueError(f'amplitude_m: must be > 0 (got {amplitude_m!r})')
    if not (math.isfinite(switch_time_s) and switch_time_s >= 0):
        raise ValueError(f'switch_time_s: must be >= 0 (got {switch_time_s!r})')
    rate_int = int(round(control_rate_hz))
    if rate_int <= 0 or abs(rate_int - control_rate_hz) > 1e-9 or 1_000_000_000 % rate_int:
        raise ValueError(f'control_rate_hz: must be an integer dividing 1e9 (got {control_rate_hz!r})')
    if record_periods < 2 or settle_periods < 0 or samples_per_period < 4:
        raise ValueError('record_periods >= 2, settle_periods >= 0, samples_per_period >= 4 required')
    if not (0 < min_rate_hz <= max_rate_hz <= control_rate_hz):
        raise ValueError('need 0 < min_rate_hz <= max_rate_hz <= control_rate_hz')
    names = [r.name for r in runs]
    if len(set(names)) != len(names) or not runs:
        raise ValueError('runs: need at least one run, with distinct names')
    params = preset('rig').with_friction(friction_N)
    out.mkdir(parents=True, exist_ok=True)
    summary = RigBagSummary(path=out)
    version = _saq_version()
    for i, run in enumerate(runs):
        info = {
            'synthetic': True,
            'note': ('SYNTHETIC DATA: simulated with the SAQ plant model, not measured on a rig. '
                     'Raw sensor channels only (no simulator truth).'),
            'generator': 'saq_sweep.thesis.rigbag.generate_rig_bag (saq make-rig-bag)',
            'saq_version': version,
            'seed': int(seed),
            'run': run.name,
            'run_index': i,
            'law': run.law,
            'damper': ({'setting': run.setting} if run.law == 'passive'
                       else {'on': run.on, 'off': run.off, 'condition': 'Phi = -z*vr > 0 (Eq. 2.12)'}),
            'mode_codes': dict(MODE_CODES),
            'params': params.as_dict(),
            'friction_N': friction_N,
            'amplitude_m': amplitude_m,
            'peak_to_peak_m': 2 * amplitude_m,
            'control_rate_hz': control_rate_hz,
            'switch_time_s': switch_time_s,
            'noise_rms': asdict(noise),
            'channels': {t: {'type': ty, 'quantity': q, 'unit': u} for t, (ty, q, u) in TOPICS.items()},
            'time': 'bag log time, ns since the start of the run (no header stamps)',
            'thesis': 'Rengarajan (1991) §4.2 rig, Table 4.1, §4.4 friction 8.6 N',
        }
        custom = {'synthetic': 'true', 'generator': 'saq make-rig-bag', 'saq_version': version,
                  'seed': str(int(seed)), 'run': run.name}
        bag = out / run.bag_name
        writer = _Writer(bag, custom)
        try:
            dur = _simulate_run(writer, run, i, seed=seed, params=params, amplitude_m=amplitude_m,
                                control_rate_hz=control_rate_hz, switch_time_s=switch_time_s,
                                noise=noise, settle_s=settle_s, settle_periods=settle_periods,
                                record_periods=record_periods, samples_per_period=samples_per_period,
                                min_rate_hz=min_rate_hz, max_rate_hz=max_rate_hz, info=info)
        except BaseException:
            writer.abort()
            raise
        writer.close()
        summary.bags.append(bag)
        summary.message_counts[run.bag_name] = dict(writer.counts)
        summary.duration_s[run.bag_name] = dur
    (out / 'SYNTHETIC.md').write_text(_synthetic_md(summary, seed, runs, noise, amplitude_m,
                                                    friction_N, switch_time_s), encoding='utf-8')
    summary.size_bytes = sum(p.stat().st_size for p in out.rglob('*') if p.is_file())
    return summary


def _synthetic_md(summary: RigBagSummary, seed: int, runs: Sequence[RigRun], noise: NoiseLevels,
                  amplitude_m: float, friction_N: float, switch_time_s: float) -> str:
    lines = [
        '# SYNTHETIC rig data -- not measured',
        '',
        'These bags were generated by `saq make-rig-bag` (`saq_sweep.thesis.rigbag.generate_rig_bag`)',
        f'with seed {seed}: the SAQ plant model of the Rengarajan (1991) §4.2 rig (Table 4.1,',
        f'{friction_N:g} N guide friction), shaker amplitude {amplitude_m * 1e3:g} mm',
        f'({2 * amplitude_m * 1e3:g} mm peak-to-peak), damper switching time {switch_time_s * 1e3:g} ms,',
        'Gaussian sensor noise (RMS per 1 kHz reading): '
        + ', '.join(f'{k} {v:g}' for k, v in asdict(noise).items()) + '.',
        '',
        'They contain raw sensor channels only, in a rig DAQ layout (see `bags/README.md`).',
        'Every bag also says `synthetic: true` in its `/rig/info` message and in',
        '`metadata.yaml` (`custom_data`).',
        '',
        '| bag | law | frequencies (Hz) | duration (s) |',
        '|---|---|---|---|',
    ]
    for run in runs:
        d = summary.duration_s.get(run.bag_name, math.nan)
        what = run.setting if run.law == 'passive' else f'{run.on}/{run.off}'
        lines.append(f'| {run.bag_name} | {run.law} ({what}) | '
                     f'{", ".join(f"{f:g}" for f in run.frequencies_hz)} | {d:.1f} |')
    return '\n'.join(lines) + '\n'

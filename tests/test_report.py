"""Tests of ``saq report`` (saq_sweep.analysis.report, cli.bags_cmd, plots.history).

Synthetic bags are written with BagWriter: the exact linear passive steady state of
the chalasani quarter car (closed form, plus a decaying transient at the start of
each segment so the steady-state detection has something to reject), sampled at
1 kHz, on the SAQ topics and on a foreign rig layout.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from saq_sweep.io import encoding as enc
from saq_sweep.io.bags import BagTruncatedWarning, BagWriter, NotABagError
from saq_sweep.analysis.mapping import MappingError, ReportError, TopicMapping
from saq_sweep.analysis.report import analyze_bag, write_report
from saq_plant.model.steady import Transmissibility

REPO = Path(__file__).resolve().parents[1]
PYTHONPATH = os.pathsep.join(str(REPO / 'src' / p) for p in ('saq_plant', 'saq_controller', 'saq_sweep'))

# chalasani preset (Table 3.1), passive, zeta = 0.25
M1, M2, K1, K2 = 240.0, 36.0, 16000.0, 160000.0
W1 = math.sqrt(K1 / M1)
C = 2 * 0.25 * W1 * M1
A = 0.01
DT_NS = 1_000_000  # 1 kHz
T0_NS = 1_000_000_000
# (omega rad/s, whole periods): ~7.5 s, 5.0 s, 4.2 s, 3.1 s
SEGMENTS = ((5.0, 6), (15.0, 12), (45.0, 30), (120.0, 60))
NU = 8.0  # transient frequency


def closed_form(w: float) -> tuple[complex, complex]:
    """Complex amplitudes X1, X2 of x = Im(X e^{iwt}) for x3 = A sin(wt)."""
    k = 1j * w * C + K1
    mat = np.array([[-M1 * w * w + k, -k], [-k, -M2 * w * w + k + K2]])
    x1, x2 = np.linalg.solve(mat, np.array([0.0, K2 * A]))
    return complex(x1), complex(x2)


def closed_T(w: float) -> tuple[float, float, float]:
    x1, x2 = closed_form(w)
    return (w * w * abs(x1) / (A * w), abs(x1 - x2) / (A * w), abs(x2 - A) / (A * w))


def signals(segments=SEGMENTS):
    """Global 1 kHz grid; segment k starts at the end of the previous whole periods."""
    starts, t = [], 0.0
    for w, n in segments:
        starts.append(t)
        t += n * 2 * math.pi / w
    n_samples = int(math.floor(t / (DT_NS * 1e-9))) + 1
    tg = np.arange(n_samples) * (DT_NS * 1e-9)
    seg = np.searchsorted(np.array(starts), tg, side='right') - 1
    out = {k: np.zeros(n_samples) for k in ('x1', 'x2', 'x3', 'v1', 'v2', 'v3', 'acc')}
    for k, (w, _n) in enumerate(segments):
        m = seg == k
        tau = tg[m] - starts[k]
        e = np.exp(1j * w * tau)
        x1, x2 = closed_form(w)
        sig = w / 2
        ex = np.exp(-sig * tau)
        g = ex * np.sin(NU * tau)
        g1 = ex * (NU * np.cos(NU * tau) - sig * np.sin(NU * tau))
        g2 = ex * ((sig * sig - NU * NU) * np.sin(NU * tau) - 2 * sig * NU * np.cos(NU * tau))
        b1, b2 = 0.2 * A, 0.1 * A
        out['x1'][m] = np.imag(x1 * e) + b1 * g
        out['x2'][m] = np.imag(x2 * e) + b2 * g
        out['x3'][m] = A * np.sin(w * tau)
        out['v1'][m] = np.imag(1j * w * x1 * e) + b1 * g1
        out['v2'][m] = np.imag(1j * w * x2 * e) + b2 * g1
        out['v3'][m] = A * w * np.cos(w * tau)
        out['acc'][m] = np.imag(-w * w * x1 * e) + b1 * g2
    return tg, seg, out


def write_saq_bag(path: Path, segments=SEGMENTS, log_offset_ns: int = 0, jitter_ns: int = 0) -> dict[str, int]:
    """SAQ topics; log time = sample time (+ an offset and a random delay: wall clock)."""
    tg, seg, s = signals(segments)
    counts = dict.fromkeys(enc.TOPICS, 0)
    rng = np.random.default_rng(1)
    with BagWriter(path) as bag:
        h = {topic: bag.add_topic(topic, ty) for topic, ty in enc.TOPICS.items()}

        def put(topic, t_ns, msg):
            delay = int(rng.integers(0, jitter_ns)) if jitter_ns else 0
            bag.write(h[topic], t_ns + log_offset_ns + delay, msg)
            counts[topic] += 1

        cmd = enc.encode_damper_cmd(enc.DamperMode.NORMAL, C, 0.0, 0)
        for i in range(len(tg)):
            t_ns = T0_NS + i * DT_NS
            k = int(seg[i])
            w = segments[k][0]
            if i == 0 or seg[i - 1] != k:
                put(enc.TOPIC_EXCITATION, t_ns, enc.encode_excitation(w, A, k, 0.0))
                put(enc.TOPIC_SEGMENT, t_ns, enc.encode_segment('start', k, w, A))
            x = (s['x1'][i], s['x2'][i], s['x3'][i])
            xd = (s['v1'][i], s['v2'][i], s['v3'][i])
            put(enc.TOPIC_CLOCK, t_ns, enc.make_clock(t_ns))
            put(enc.TOPIC_JOINT_STATES, t_ns, enc.encode_joint_states(t_ns, x, xd, (C * (xd[0] - xd[1]), 0.0, 0.0)))
            put(enc.TOPIC_IMU, t_ns, enc.encode_imu(t_ns, s['acc'][i]))
            put(enc.TOPIC_MEASUREMENTS, t_ns, enc.encode_measurements_from_state(t_ns, x, xd))
            if i % 10 == 0:
                put(enc.TOPIC_DAMPER_CMD, t_ns, cmd)
            if i == len(tg) - 1 or seg[i + 1] != k:
                ta, tsu, tti = closed_T(w)
                payload = {'amplitude_m': A, 'event': 'end', 'index': k, 'omega_rad_s': w, 'status': 'ok',
                           'T_acc': ta, 'T_susp': tsu, 'T_tire': tti, 'periods': 7}
                put(enc.TOPIC_SEGMENT, t_ns, enc.make_string(json.dumps(payload, sort_keys=True)))
    return counts


RIG_MAPPING = """\
# a rig layout: no excitation topic, no segment markers
base_displacement: {topic: /rig/shaker, type: std_msgs/msg/Float64, field: data}
sprung_acceleration: {topic: /rig/accel, type: std_msgs/Float64, field: data, scale: 0.5}
suspension_deflection: {topic: /rig/lvdt, type: std_msgs/msg/Float64MultiArray, field: 'data[0]'}
tire_deflection: {topic: /rig/lvdt, type: std_msgs/msg/Float64MultiArray, field: 'data[1]'}
damper_force: {topic: /rig/force, type: std_msgs/msg/Float64, field: data}
analysis: {tol: 1.0e-3, max_periods: 3}
"""


def write_rig_bag(path: Path) -> None:
    tg, _seg, s = signals()
    T = enc.TYPESTORE.types
    f64, arr = T['std_msgs/msg/Float64'], 'std_msgs/msg/Float64MultiArray'
    with BagWriter(path) as bag:
        hs = bag.add_topic('/rig/shaker', 'std_msgs/msg/Float64')
        ha = bag.add_topic('/rig/accel', 'std_msgs/msg/Float64')
        hl = bag.add_topic('/rig/lvdt', arr)
        hf = bag.add_topic('/rig/force', 'std_msgs/msg/Float64')
        for i in range(len(tg)):
            t_ns = T0_NS + i * DT_NS
            bag.write(hs, t_ns, f64(data=float(s['x3'][i])))
            bag.write(ha, t_ns, f64(data=float(2.0 * s['acc'][i])))  # mapping scales by 0.5
            bag.write(hl, t_ns, enc.make_float64_array('z,tire', [s['x1'][i] - s['x2'][i], s['x2'][i] - s['x3'][i]]))
            bag.write(hf, t_ns, f64(data=float(C * (s['v1'][i] - s['v2'][i]))))


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    root = tmp_path_factory.mktemp('bags')
    saq = root / 'saq_run'
    counts = write_saq_bag(saq)
    rig = root / 'rig_run'
    write_rig_bag(rig)
    mapping = root / 'rig_mapping.yaml'
    mapping.write_text(RIG_MAPPING)
    cut = root / 'saq_cut'
    shutil.copytree(saq, cut)
    (cut / 'saq_run_0.mcap').rename(cut / 'saq_cut_0.mcap')
    meta = (cut / 'metadata.yaml').read_text().replace('saq_run_0.mcap', 'saq_cut_0.mcap')
    (cut / 'metadata.yaml').write_text(meta)
    mcap = cut / 'saq_cut_0.mcap'
    os.truncate(mcap, int(mcap.stat().st_size * 0.55))
    return {'saq': saq, 'counts': counts, 'rig': rig, 'mapping': mapping, 'cut': cut, 'root': root}


def expected_T() -> np.ndarray:
    return np.array([closed_T(w) for w, _ in SEGMENTS])


def assert_T(trans: Transmissibility, rows=None, rtol=3e-4):
    """T against the closed form; 3e-4 default (observed <= 5.2e-5: the 5 rad/s segment's
    deliberate transient)."""
    exp = expected_T() if rows is None else expected_T()[rows]
    got = np.column_stack([trans.T_acc, trans.T_susp, trans.T_tire])
    assert got.shape == exp.shape
    np.testing.assert_allclose(got, exp, rtol=rtol)


def run_cli(*argv, cwd=None):
    env = dict(os.environ, PYTHONPATH=PYTHONPATH)
    return subprocess.run([sys.executable, '-m', 'saq_sweep.cli', *map(str, argv)],
                          capture_output=True, text=True, env=env, cwd=cwd, timeout=300)


# --- (a) SAQ layout ----------------------------------------------------------

def test_saq_bag_matches_closed_form(bags):
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        rep = analyze_bag(bags['saq'])
    tr = rep.transmissibility
    np.testing.assert_allclose(tr.omega_rad_s, [w for w, _ in SEGMENTS])
    assert tr.status == ('converged',) * len(SEGMENTS)
    assert_T(tr)
    assert rep.message_counts == bags['counts']
    assert rep.messages_read == sum(c for t, c in bags['counts'].items() if t != enc.TOPIC_CLOCK)
    assert not rep.truncated
    for q, (w, n) in zip(rep.segments, SEGMENTS):
        assert q.omega_source == 'excitation'
        assert q.amplitude_m == A
        assert q.converged and 2 <= q.periods <= 4
        assert q.periods_available in (n - 1, n)
        assert q.amplitude_fit_m == pytest.approx(A, rel=1e-12)  # observed <= 5.3e-15
        assert q.thd_acc < 3e-4  # sinusoid (+ the last of the transient at 5 rad/s: 5.4e-5)
        assert q.switches_per_period == 0.0
        assert q.marker_status == 'ok'
        assert q.reference is not None and q.reference_max_rel_diff < 3e-4  # observed <= 5.2e-5
    assert rep.reference is not None
    assert_T(rep.reference, rtol=1e-12)


def test_peak_refinement_accuracy(bags):
    """Sample maxima at 120 rad/s can miss the peak by up to 1.8e-3; the parabola gets
    < 2e-6 (observed 2.0e-7)."""
    rep = analyze_bag(bags['saq'])
    got = np.array([rep.transmissibility.T_acc, rep.transmissibility.T_susp, rep.transmissibility.T_tire]).T
    err = np.abs(got / expected_T() - 1)
    assert np.max(err[1:]) < 2e-6  # settled segments (15..120 rad/s)
    assert np.max(err[0]) < 3e-4  # 5 rad/s: the last of the deliberate transient (5.2e-5; 1e-4 was < 2x)


def test_excitation_only_and_estimated_segmentation(bags):
    """Without segment markers (excitation topic) and without both (sine-fit path)."""
    base = TopicMapping.saq_default()
    from dataclasses import replace
    rep = analyze_bag(bags['saq'], replace(base, segment=None))
    assert [q.omega_source for q in rep.segments] == ['excitation'] * 4
    assert_T(rep.transmissibility)
    rep = analyze_bag(bags['saq'], replace(base, segment=None, excitation=None))
    assert [q.omega_source for q in rep.segments] == ['estimated'] * 4
    np.testing.assert_allclose(rep.transmissibility.omega_rad_s, [w for w, _ in SEGMENTS], rtol=1e-6)
    assert_T(rep.transmissibility)


def test_wall_clock_log_times(tmp_path):
    """A live recording: log times on the wall clock with delivery jitter, stamps in sim time."""
    segs = ((15.0, 10), (60.0, 30))
    bag = tmp_path / 'wall'
    write_saq_bag(bag, segs, log_offset_ns=1_765_000_000_000_000_000, jitter_ns=400_000)
    rep = analyze_bag(bag)
    assert rep.transmissibility.status == ('converged', 'converged')
    exp = np.array([closed_T(w) for w, _ in segs])
    got = np.column_stack([rep.transmissibility.T_acc, rep.transmissibility.T_susp, rep.transmissibility.T_tire])
    np.testing.assert_allclose(got, exp, rtol=5e-8)  # observed 5.1e-9
    assert rep.segments[0].t_start_s == pytest.approx(0.0, abs=1e-3)
    assert rep.segments[1].t_start_s == pytest.approx(10 * 2 * math.pi / 15.0, abs=2e-3)


# --- (b) foreign layout + mapping YAML ------------------------------------------

def test_rig_layout_with_mapping(bags):
    mapping = TopicMapping.from_yaml(bags['mapping'])
    assert mapping.excitation is None and mapping.segment is None
    assert mapping.sprung_acceleration.type == 'std_msgs/msg/Float64'
    assert mapping.analysis.max_periods == 3
    rep = analyze_bag(bags['rig'], mapping)
    assert rep.message_counts == {t: len(signals()[0]) for t in ('/rig/accel', '/rig/force', '/rig/lvdt', '/rig/shaker')}
    assert [q.omega_source for q in rep.segments] == ['estimated'] * 4
    np.testing.assert_allclose(rep.transmissibility.omega_rad_s, [w for w, _ in SEGMENTS], rtol=1e-6)
    assert rep.transmissibility.status == ('converged',) * 4
    assert_T(rep.transmissibility)
    for q in rep.segments:
        assert q.amplitude_m == pytest.approx(A, rel=1e-6)
        assert math.isnan(q.switches_per_period)  # no damper mode mapped
        assert q.periods <= 3


def test_mapping_errors(tmp_path, bags):
    bad = tmp_path / 'bad.yaml'
    bad.write_text('base_displacment: {topic: /x, type: std_msgs/msg/Float64, field: data}\n')
    with pytest.raises(MappingError, match='base_displacment: unknown key'):
        TopicMapping.from_yaml(bad)
    bad.write_text(RIG_MAPPING.replace("'data[0]'", "'data[0'"))
    with pytest.raises(MappingError, match='suspension_deflection.*invalid field path'):
        TopicMapping.from_yaml(bad)
    bad.write_text(RIG_MAPPING.replace("field: 'data[1]'", "field: 'data[7]'"))
    with pytest.raises(ReportError, match=r"/rig/lvdt: field 'data\[7\]'"):
        analyze_bag(bags['rig'], TopicMapping.from_yaml(bad))
    with pytest.raises(ReportError, match='/saq/joint_states .*not in bag'):
        analyze_bag(bags['rig'])  # SAQ mapping on a rig bag
    r = run_cli('report', bags['rig'], '--out', tmp_path / 'o', '--mapping', bad)
    assert r.returncode == 2 and r.stderr.count('\n') == 1
    assert r.stderr.startswith("saq report: error: BAG: /rig/lvdt: field 'data[7]'")


# --- (c) truncated bag --------------------------------------------------------

def test_truncated_bag_reports_complete_segments(bags):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        rep = analyze_bag(bags['cut'])
    trunc = [w for w in caught if issubclass(w.category, BagTruncatedWarning)]
    assert len(trunc) == 1 and len(caught) == 1
    assert 'is truncated; 1 complete segments reported' in str(trunc[0].message)
    assert rep.truncated
    assert len(rep.segments) == 1
    assert_T(rep.transmissibility, rows=[0])


def test_truncated_bag_cli_one_warning_line(bags, tmp_path):
    out = tmp_path / 'cut'
    r = run_cli('report', bags['cut'], '--out', out)
    assert r.returncode == 0, r.stderr
    assert r.stderr == f'saq report: warning: {bags["cut"]} is truncated; 1 complete segments reported\n'
    got = Transmissibility.from_csv((out / 'transmissibility.csv').read_text())
    assert len(got.omega_rad_s) == 1


# --- (d) not a bag ------------------------------------------------------------

def test_not_a_bag(tmp_path):
    empty = tmp_path / 'empty'
    empty.mkdir()
    text = tmp_path / 'notes.txt'
    text.write_text('hello\n')
    for p in (empty, text, tmp_path / 'missing'):
        with pytest.raises(NotABagError, match=str(p)):
            analyze_bag(p)
        r = run_cli('report', p, '--out', tmp_path / 'out')
        assert r.returncode == 2
        assert r.stdout == ''
        lines = r.stderr.splitlines()
        assert len(lines) == 1 and lines[0].startswith('saq report: error: ') and str(p) in lines[0]
        assert not (tmp_path / 'out').exists()


# --- (e) plots ------------------------------------------------------------------

def test_write_report_and_plots(bags, tmp_path):
    rep = analyze_bag(bags['saq'])
    out = tmp_path / 'r'
    written = write_report(rep, out)
    names = {p.name for p in written}
    assert {'transmissibility.csv', 'segments.csv', 'report.yaml', 'transmissibility.png',
            'reference_transmissibility.csv'} <= names
    assert {f'lissajous_{k}.png' for k in range(4)} <= names
    for p in written:
        if p.suffix == '.png':
            assert p.stat().st_size > 10_000, p
    assert not [p for p in out.iterdir() if p.name.startswith('.')]  # no temporaries left
    back = Transmissibility.from_csv((out / 'transmissibility.csv').read_text())
    assert_T(back)
    seg = (out / 'segments.csv').read_text().splitlines()
    assert seg[0].startswith('index,omega_rad_s,amplitude_m,omega_source')
    assert len(seg) == 5


def test_history_plots(tmp_path):
    from saq_controller.laws import make_law
    from saq_plant.model.params import preset
    from saq_sweep.plots.history import plot_lissajous, plot_time_history
    from saq_plant.model.steady import steady_state

    p = preset('chalasani')
    law = make_law('type1', {'zeta': 0.25}, omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    r = steady_state(p, law, 0.5 * p.omega1_rad_s, 0.01, history=True)
    assert r.history is not None
    h = plot_time_history(r.history, tmp_path / 'hist.png')
    li = plot_lissajous(r.history.z_m, r.history.fd_N, tmp_path / 'liss.png', 'type 1, ω/ω1 = 0.5')
    for f in (h, li):
        assert f.exists() and f.stat().st_size > 10_000
    with pytest.raises(ValueError, match='differ in length'):
        plot_lissajous([0.0, 1.0], [1.0], tmp_path / 'x.png')


# --- (f) CLI end to end -------------------------------------------------------------

def test_cli_end_to_end(bags, tmp_path):
    out = tmp_path / 'rep'
    r = run_cli('report', bags['saq'], '--out', out, '--label', 'passive ζ=0.25')
    assert r.returncode == 0, r.stderr
    assert r.stderr == ''  # no TTY: no progress bar
    assert 'saq report:' in r.stdout and '4 segments (4 converged)' in r.stdout
    got = Transmissibility.from_csv((out / 'transmissibility.csv').read_text())
    assert_T(got)
    assert (out / 'transmissibility.png').stat().st_size > 10_000
    # no silent overwrite
    r = run_cli('report', bags['saq'], '--out', out)
    assert r.returncode == 2 and 'not empty' in r.stderr and r.stderr.count('\n') == 1


def test_cli_several_bags_overlaid(bags, tmp_path):
    out = tmp_path / 'both'
    r = run_cli('report', bags['saq'], bags['rig'], '--out', out, '--label', 'SAQ', '--label', 'rig',
                '--mapping', bags['mapping'])
    # the rig mapping does not fit the SAQ bag: one error line, nothing written
    assert r.returncode == 2 and r.stderr.count('\n') == 1 and not out.exists()
    r = run_cli('report', bags['saq'], bags['cut'], '--out', out)
    assert r.returncode == 0, r.stderr
    assert (out / 'transmissibility.png').stat().st_size > 10_000
    for d in ('saq_run', 'saq_cut'):
        assert (out / d / 'transmissibility.csv').exists() and (out / d / 'segments.csv').exists()
    r = run_cli('report', bags['saq'], '--out', tmp_path / 'x', '--label', 'a', '--label', 'b')
    assert r.returncode == 2 and '--label' in r.stderr


def test_report_cmd_imports_light():
    """bags_cmd's top level (saq report) (with the CLI's shared helpers) imports no numerics."""
    code = ('import sys; import saq_sweep.cli.bags_cmd; '
            'bad = [m for m in ("numpy", "rosbags", "matplotlib", "saq_sweep.analysis.report") if m in sys.modules]; '
            'print(bad); sys.exit(1 if bad else 0)')
    r = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                       env=dict(os.environ, PYTHONPATH=PYTHONPATH))
    assert r.returncode == 0, r.stdout + r.stderr


def test_progress_bar_only_on_a_tty(bags, tmp_path, monkeypatch, capsys):
    import io

    from saq_sweep import cli

    class TTY(io.StringIO):
        def isatty(self):
            return True

    fake = TTY()
    monkeypatch.setattr(sys, 'stderr', fake)
    assert cli.main(['report', str(bags['saq']), '--out', str(tmp_path / 'tty')]) == 0
    assert 'msg' in fake.getvalue() and '%' in fake.getvalue()  # tqdm drew on the "terminal"
    monkeypatch.setattr(sys, 'stderr', io.StringIO())
    assert cli.main(['report', str(bags['saq']), '--out', str(tmp_path / 'quiet')]) == 0
    assert sys.stderr.getvalue() == ''


def test_quasi_periodic_block_test():
    """Peaks wandering by 0.3 % from period to period (sampled controller): the block test."""
    from saq_sweep.analysis.bagdata import Series
    from saq_sweep.analysis.mapping import AnalysisSettings
    from saq_sweep.analysis.report import analyze_segment
    from saq_sweep.analysis.segmentation import SegmentSpan

    w = 20.0
    t = np.arange(0, 40 * 2 * math.pi / w, 1e-3)
    wobble = 1 + 3e-3 * np.sin(2 * math.pi * t * w / (2 * math.pi) / 2.7)  # beats over 2.7 periods
    series = {'base_displacement': Series(t, A * np.sin(w * t)),
              'sprung_acceleration': Series(t, 2.0 * np.sin(w * t + 0.3) * wobble),
              'suspension_deflection': Series(t, 1e-3 * np.sin(w * t + 0.1)),
              'tire_deflection': Series(t, 2e-4 * np.sin(w * t + 0.2))}
    seg = SegmentSpan(0, 0.0, float(t[-1]), w, A, 'excitation')
    q, _ = analyze_segment(seg, series, AnalysisSettings())
    assert q.converged and q.periods == 10
    assert q.T_acc == pytest.approx(2.0 * (1 + 3e-3) / (A * w), rel=2e-4)
    q, _ = analyze_segment(seg, series, AnalysisSettings(block=1))
    assert not q.converged

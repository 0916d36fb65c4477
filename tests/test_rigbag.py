"""SYNTHETIC shaker-rig bags (saq_sweep.thesis.rigbag, saq make-rig-bag) and the shipped bags."""

from __future__ import annotations

import argparse
import functools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from saq_sweep.thesis import rigbag
from saq_sweep.io.bags import BagReader
from saq_sweep.thesis.rigbag import MODE_CODES, TOPICS, NoiseLevels, RigRun, generate_rig_bag

REPO = Path(__file__).resolve().parents[1]
SHIPPED = REPO / 'bags' / 'rig_synthetic'
MAPPING = REPO / 'bags' / 'rig_mapping.yaml'

SMALL = (RigRun('passive_firm', 'passive', (2.0, 3.0, 5.0), setting='firm'),
         RigRun('type4_firm_soft', 'type4', (1.0, 1.5), on='firm', off='soft'))


def _messages(bag: Path) -> dict[str, list[tuple[int, object]]]:
    out: dict[str, list[tuple[int, object]]] = {}
    with BagReader(bag) as r:
        for topic, t, msg in r.messages():
            out.setdefault(topic, []).append((t, msg.data))
    return out


@pytest.fixture(scope='module')
def small(tmp_path_factory):
    root = tmp_path_factory.mktemp('rig')
    a = generate_rig_bag(root / 'a', seed=7, runs=SMALL)
    b = generate_rig_bag(root / 'b', seed=7, runs=SMALL)
    quiet = generate_rig_bag(root / 'quiet', seed=7, runs=SMALL[:1],
                             noise=NoiseLevels(0.0, 0.0, 0.0, 0.0, 0.0))
    return a, b, quiet


def test_layout_topics_types_and_synthetic_flag(small):
    a = small[0]
    assert [p.name for p in a.bags] == ['synthetic_passive_firm', 'synthetic_type4_firm_soft']
    assert 'SYNTHETIC' in (a.path / 'SYNTHETIC.md').read_text(encoding='utf-8')
    for bag in a.bags:
        with BagReader(bag) as r:
            assert r.topics() == {t: ty for t, (ty, _q, _u) in TOPICS.items()}
            info_msgs = list(r.messages('/rig/info'))
        assert len(info_msgs) == 1 and info_msgs[0][1] == 0
        info = json.loads(info_msgs[0][2].data)
        assert info['synthetic'] is True and 'SYNTHETIC' in info['note']
        assert info['seed'] == 7 and info['friction_N'] == 8.6 and info['switch_time_s'] == 0.18
        assert info['amplitude_m'] == pytest.approx(6.35e-3) and info['peak_to_peak_m'] == pytest.approx(12.7e-3)
        assert info['params']['m1_kg'] == 106.0 and info['params']['k2_N_m'] == 28643.0
        assert info['noise_rms']['accel_m_s2'] == 0.02 and info['saq_version']
        meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        assert meta['custom_data']['synthetic'] == 'true' and meta['storage_identifier'] == 'mcap'
        # raw channels only: no SAQ truth/marker topics
        assert not any(t.startswith('/saq/') for t in meta_topics(meta))


def meta_topics(meta: dict) -> list[str]:
    return [t['topic_metadata']['name'] for t in meta['topics_with_message_count']]


def test_deterministic_with_seed(small, tmp_path):
    a, b, _ = small
    for pa, pb in zip(a.bags, b.bags):
        assert _messages(pa) == _messages(pb)
    other = generate_rig_bag(tmp_path / 'c', seed=8, runs=SMALL[:1])
    ma, mc = _messages(a.bags[0]), _messages(other.bags[0])
    assert [t for t, _ in ma['/rig/accel/sprung']] == [t for t, _ in mc['/rig/accel/sprung']]
    assert ma['/rig/accel/sprung'] != mc['/rig/accel/sprung']


def test_noise_statistics(small):
    """Passive: the trajectory does not depend on the noise, so noisy - quiet = noise."""
    a, _, quiet = small
    noisy, clean = _messages(a.bags[0]), _messages(quiet.bags[0])
    nl = NoiseLevels()
    expected = {'/rig/shaker/displacement': nl.shaker_m, '/rig/accel/sprung': nl.accel_m_s2,
                '/rig/lvdt/suspension': nl.lvdt_m, '/rig/lvdt/tire': nl.lvdt_m,
                '/rig/lvt/relative_velocity': nl.lvt_m_s, '/rig/damper/force': nl.force_N}
    for topic, sigma in expected.items():
        tn, vn = zip(*noisy[topic])
        tq, vq = zip(*clean[topic])
        assert tn == tq
        d = np.array(vn) - np.array(vq)
        assert len(d) > 1000
        assert abs(d.mean()) < 4 * sigma / math.sqrt(len(d)), topic
        assert d.std() == pytest.approx(sigma, rel=0.08), topic


def test_sample_rates_follow_the_schedule(small):
    with BagReader(small[0].bags[0]) as r:
        info = json.loads(next(iter(r.messages('/rig/info')))[2].data)
        t = np.array([t for _, t, _ in r.messages('/rig/shaker/displacement')])
    for seg in info['schedule']:
        sel = (t >= seg['t_start_s'] * 1e9) & (t < seg['t_end_s'] * 1e9)
        dt = np.diff(t[sel])
        assert np.all(dt == round(1e9 / seg['sample_rate_hz']))
        assert seg['sample_rate_hz'] >= 50 * seg['frequency_hz'] or seg['sample_rate_hz'] == 500
    assert [s['frequency_hz'] for s in info['schedule']] == [2.0, 3.0, 5.0]


def test_switching_time_180_ms(small):
    msgs = _messages(small[0].bags[1])  # type 4
    cmd = msgs['/rig/damper/command']
    mode = msgs['/rig/damper/mode']
    assert cmd[0] == (0, MODE_CODES['soft']) and mode[0] == (0, MODE_CODES['soft'])
    assert len(mode) > 5 and len(cmd) >= len(mode)
    delay = 180_000_000
    cmd_t = np.array([t for t, _ in cmd])
    cmd_v = [v for _, v in cmd]
    # first switch: the valve was idle, so it completes exactly 180 ms after the command
    assert mode[1][0] - cmd[1][0] == delay and mode[1][1] == cmd[1][1]
    prev = mode[0][0]
    for t, v in mode[1:]:
        assert t - prev >= delay  # one switch at a time
        j = int(np.searchsorted(cmd_t, t - delay, side='right')) - 1
        assert cmd_v[j] == v  # the setting commanded when this switch started
        prev = t
    # passive: one command, never a switch
    passive = _messages(small[0].bags[0])
    assert passive['/rig/damper/command'] == [(0, MODE_CODES['firm'])]
    assert passive['/rig/damper/mode'] == [(0, MODE_CODES['firm'])]


def test_report_recovers_ideal_transmissibility(small):
    from saq_controller.laws import make_law
    from saq_plant.model.dampers import damper_model
    from saq_plant.model.params import preset
    from saq_sweep.analysis.mapping import TopicMapping
    from saq_sweep.analysis.report import analyze_bag
    from saq_plant.model.steady import sweep

    rep = analyze_bag(small[0].bags[0], TopicMapping.from_yaml(MAPPING))
    assert len(rep.segments) == 3
    f = np.array([q.omega_rad_s for q in rep.segments]) / (2 * math.pi)
    np.testing.assert_allclose(f, [2.0, 3.0, 5.0], rtol=2e-4)  # observed 2.3e-5
    assert all(q.converged for q in rep.segments)
    assert all(q.amplitude_m == pytest.approx(6.35e-3, rel=2e-3) for q in rep.segments)  # observed 6.6e-4
    p = preset('rig').with_friction(8.6)
    law = make_law('passive', dampers={'damper': damper_model('firm')},
                   omega1_rad_s=p.omega1_rad_s, m1_kg=p.m1_kg)
    ideal = sweep(p, law, 2 * math.pi * np.array([2.0, 3.0, 5.0]), 6.35e-3)
    # the noisy synthetic bag against the ideal engine: observed 7.6e-3 (T_acc), 2.6e-2
    # (T_susp), 1.1e-2 (T_tire); one 5 % bar was < 2x the T_susp difference
    for name, rtol in (('T_acc', 0.03), ('T_susp', 0.08), ('T_tire', 0.04)):
        got = getattr(rep.transmissibility, name)
        np.testing.assert_allclose(got, getattr(ideal, name), rtol=rtol, err_msg=name)


def test_generate_refuses_non_empty_out(tmp_path):
    (tmp_path / 'x.txt').write_text('x')
    with pytest.raises(FileExistsError):
        generate_rig_bag(tmp_path, runs=SMALL[:1])
    with pytest.raises(ValueError):
        RigRun('bad', 'type2', (1.0,))


def test_make_rig_bag_command(tmp_path, monkeypatch, capsys):
    from saq_sweep import cli
    from saq_sweep.cli.bags_cmd import register_make_rig_bag as register, run_make_rig_bag as run

    small_runs = (RigRun('passive_soft', 'passive', (3.0,), setting='soft'),)
    monkeypatch.setattr(rigbag, 'generate_rig_bag', functools.partial(generate_rig_bag, runs=small_runs))
    out = tmp_path / 'bags'
    assert run(argparse.Namespace(out=out, seed=3)) == 0
    assert 'SYNTHETIC' in capsys.readouterr().out
    with BagReader(out / 'synthetic_passive_soft') as r:
        info = json.loads(next(iter(r.messages('/rig/info')))[2].data)
    assert info['seed'] == 3 and info['synthetic'] is True
    with pytest.raises(cli.CliError, match='not empty'):
        run(argparse.Namespace(out=out, seed=0))
    assert cli.COMMANDS['make-rig-bag'] == 'bags_cmd:register_make_rig_bag'
    assert cli.main(['make-rig-bag', '--out', str(out)]) == 2
    assert 'saq make-rig-bag: error: --out:' in capsys.readouterr().err
    assert callable(register)


def test_shipped_rig_bags():
    assert SHIPPED.is_dir(), 'bags/rig_synthetic missing (saq make-rig-bag --out bags/rig_synthetic)'
    size = sum(p.stat().st_size for p in SHIPPED.rglob('*') if p.is_file())
    assert size <= 8 * 1024 * 1024, size
    assert 'SYNTHETIC' in (SHIPPED / 'SYNTHETIC.md').read_text(encoding='utf-8')
    bags = sorted(p for p in SHIPPED.iterdir() if p.is_dir())
    assert [b.name for b in bags] == ['synthetic_passive_firm', 'synthetic_passive_normal',
                                      'synthetic_passive_soft', 'synthetic_type4_firm_soft']
    for bag in bags:
        with BagReader(bag) as r:
            assert set(r.topics()) == set(TOPICS)
            info = json.loads(next(iter(r.messages('/rig/info')))[2].data)
        assert info['synthetic'] is True and info['seed'] == 0
        meta = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
        assert meta['custom_data']['synthetic'] == 'true'

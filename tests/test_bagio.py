"""Tests of saq_sweep.io.bags (rosbag2 MCAP bags) and saq_sweep.io.encoding."""
from __future__ import annotations

import os
import queue
import signal
import subprocess
import sys
import textwrap
import threading
import warnings
from pathlib import Path

import numpy as np
import pytest
import yaml

from saq_sweep.io import encoding as enc
from saq_sweep.io.bags import (
    BagError,
    BagExistsError,
    BagReader,
    BagTruncatedWarning,
    BagWriter,
    NotABagError,
    TruncatedBagError,
)

SRC = Path(__file__).resolve().parents[1] / 'src' / 'saq_sweep'


# --- helpers ---------------------------------------------------------------

def norm(m):
    """Nested plain-Python view of a rosbags, mcap_ros2 or rclpy message."""
    if isinstance(m, (str, bool, int, float)):
        return m
    if isinstance(m, np.generic):
        return m.item()
    if isinstance(m, (list, tuple, np.ndarray)) or type(m).__name__ == 'array':
        return [norm(x) for x in m]
    if hasattr(m, 'get_fields_and_field_types'):  # rclpy
        fields = list(m.get_fields_and_field_types())
    elif hasattr(m, '__dataclass_fields__'):  # rosbags
        fields = [f for f in m.__dataclass_fields__ if f != '__msgtype__']
    else:  # mcap_ros2 dynamic classes
        fields = list(m.__slots__)
    return {f: norm(getattr(m, f)) for f in fields}


def sample_messages(n: int):
    """n steps x 7 SAQ topics; unique, increasing log times in write order."""
    out = []
    for i in range(n):
        base = 1_000_000_000 + i * 1_000_000
        x = [0.01 * i, 0.005 * i, 0.002 * i]
        xd = [0.1 + i, 0.2 + i, 0.3 + i]
        msgs = [
            (enc.TOPIC_CLOCK, enc.make_clock(base)),
            (enc.TOPIC_JOINT_STATES, enc.encode_joint_states(base, x, xd, [10.0 * i, 0.5, -0.5])),
            (enc.TOPIC_IMU, enc.encode_imu(base, -9.81 + i)),
            (enc.TOPIC_MEASUREMENTS, enc.encode_measurements_from_state(base, x, xd)),
            (enc.TOPIC_DAMPER_CMD, enc.encode_damper_cmd(enc.DamperMode.FIRM, 1500.0, 0.0, i)),
            (enc.TOPIC_EXCITATION, enc.encode_excitation(2 * np.pi, 0.01, i // 10, 0.1 * i)),
            (enc.TOPIC_SEGMENT, enc.encode_segment('start', i, 6.28, 0.01)),
        ]
        out.extend((topic, base + k, msg) for k, (topic, msg) in enumerate(msgs))
    return out


def write_bag(path: Path, n: int = 20, **kw):
    expected = sample_messages(n)
    with BagWriter(path, **kw) as bag:
        handles = {t: bag.add_topic(t, ty) for t, ty in enc.TOPICS.items()}
        for topic, t, msg in expected:
            bag.write(handles[topic], t, msg)
    return expected


def read_with_mcap(mcap_path: Path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with mcap_path.open('rb') as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        return [(ch.topic, m.log_time, dec)
                for _s, ch, m, dec in reader.iter_decoded_messages(log_time_order=True)]


def rclpy_or_skip():
    pytest.importorskip('rclpy')
    ser = pytest.importorskip('rclpy.serialization')
    pytest.importorskip('sensor_msgs.msg')
    return ser


# --- round trip ----------------------------------------------------------------

def test_round_trip_both_readers(tmp_path):
    bag = tmp_path / 'run1'
    expected = write_bag(bag, n=20)
    assert sorted(os.listdir(bag)) == ['metadata.yaml', 'run1_0.mcap']
    assert sorted(os.listdir(tmp_path)) == ['run1']  # temp sibling removed

    with BagReader(bag) as r:
        assert r.topics() == dict(enc.TOPICS)
        assert r.count() == len(expected)
        assert all(r.count(t) == 20 for t in enc.TOPICS)
        assert r.count('/nope') == 0
        assert r.duration_ns == expected[-1][1] - expected[0][1]
        assert not r.truncated
        got = list(r.messages())
        only_imu = list(r.messages(enc.TOPIC_IMU))
    assert [(t, ts) for t, ts, _ in got] == [(t, ts) for t, ts, _ in expected]
    for (_, _, want), (_, _, have) in zip(expected, got):
        assert norm(have) == norm(want)
    assert [m.linear_acceleration.z for _, _, m in only_imu] == [-9.81 + i for i in range(20)]

    independent = read_with_mcap(bag / 'run1_0.mcap')
    assert len(independent) == len(expected)
    for (t, ts, want), (t2, ts2, have) in zip(expected, independent):
        assert (t2, ts2) == (t, ts)
        assert norm(have) == norm(want)


def test_metadata_yaml(tmp_path):
    expected = write_bag(tmp_path / 'b', n=5)
    info = yaml.safe_load((tmp_path / 'b' / 'metadata.yaml').read_text())
    info = info['rosbag2_bagfile_information']
    assert info['version'] == 9
    assert info['storage_identifier'] == 'mcap'
    assert info['relative_file_paths'] == ['b_0.mcap']
    assert info['message_count'] == len(expected)
    counts = {x['topic_metadata']['name']: x['message_count']
              for x in info['topics_with_message_count']}
    assert counts == {t: 5 for t in enc.TOPICS}
    assert info['files'][0]['path'] == 'b_0.mcap'


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_chunk_compression_round_trip(tmp_path, compression):
    """MCAP chunk compression as rosbag2's MCAP storage writes it: each chunk names its
    compression, metadata.yaml's rosbag2 compression fields stay empty, rosbags and
    the mcap reader (mcap-ros2-support) decode every message."""
    from mcap.reader import make_reader
    from rosbags.rosbag2 import Reader

    bag = tmp_path / compression
    expected = write_bag(bag, n=300, chunk_size=8192, compression=compression)
    mcap_file = bag / f'{compression}_0.mcap'
    with mcap_file.open('rb') as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    assert len(chunks) > 1
    want = '' if compression == 'none' else compression
    assert {c.compression for c in chunks} == {want}
    if compression != 'none':
        assert sum(c.compressed_size for c in chunks) < 0.5 * sum(c.uncompressed_size for c in chunks)
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    assert info['compression_format'] == '' and info['compression_mode'] == ''
    assert info['custom_data'] == {'mcap_chunk_compression': compression}

    with Reader(bag) as r:  # rosbags' own rosbag2 reader, no SAQ code
        raw = [(c.topic, t, bytes(d)) for c, t, d in r.messages()]
        assert r.message_count == len(expected)
    assert [(t, ts) for t, ts, _ in raw] == [(t, ts) for t, ts, _ in expected]
    with BagReader(bag) as r:
        got = list(r.messages())
    for (_, _, m), (_, _, m2) in zip(expected, got, strict=True):
        assert norm(m) == norm(m2)
    independent = read_with_mcap(mcap_file)
    assert [(t, ts) for t, ts, _ in independent] == [(t, ts) for t, ts, _ in expected]
    for (_, _, m), (_, _, m2) in zip(expected, independent, strict=True):
        assert norm(m) == norm(m2)


def test_bad_compression_is_one_error_and_writes_nothing(tmp_path):
    with pytest.raises(ValueError, match=r"^compression: must be one of zstd, lz4, none \(got 'gzip'\)$"):
        BagWriter(tmp_path / 'b', compression='gzip')
    assert list(tmp_path.iterdir()) == []


def test_existing_path_raises_and_is_untouched(tmp_path):
    target = tmp_path / 'bag'
    target.mkdir()
    (target / 'keep.txt').write_text('precious')
    with pytest.raises(BagExistsError, match='exists'):
        BagWriter(target)
    assert os.listdir(target) == ['keep.txt']
    assert (target / 'keep.txt').read_text() == 'precious'
    assert sorted(os.listdir(tmp_path)) == ['bag']
    assert issubclass(BagExistsError, BagError)
    # an empty directory counts as existing too
    (tmp_path / 'empty').mkdir()
    with pytest.raises(BagExistsError):
        BagWriter(tmp_path / 'empty')


def test_exception_inside_with_leaves_finalized_bag(tmp_path):
    bag = tmp_path / 'crash'
    with pytest.raises(RuntimeError, match='boom'):
        with BagWriter(bag) as w:
            h = w.add_topic(enc.TOPIC_CLOCK, enc.CLOCK)
            for i in range(7):
                w.write(h, i, enc.make_clock(i))
            assert not bag.exists()  # invisible under the final name while open
            raise RuntimeError('boom')
    assert (bag / 'metadata.yaml').exists()
    with BagReader(bag) as r:
        assert not r.truncated
        assert [norm(m)['clock']['nanosec'] for _, _, m in r.messages()] == list(range(7))


def test_close_idempotent_and_closed_errors(tmp_path):
    w = BagWriter(tmp_path / 'c')
    h = w.add_topic(enc.TOPIC_SEGMENT, enc.STRING)
    w.write(h, 5, enc.make_string('x'))
    w.close()
    w.close()
    with pytest.raises(BagError):
        w.write(h, 6, enc.make_string('y'))
    with BagWriter(tmp_path / 'd') as w2:
        w2.add_topic('/a', enc.STRING)
        with pytest.raises(BagError):
            w2.add_topic('/a', enc.STRING)
        with pytest.raises(BagError):
            w2.add_topic('/b', 'nope_msgs/msg/Nope')
    with BagReader(tmp_path / 'c') as r:
        assert r.count() == 1


# --- damaged input ------------------------------------------------------------

def test_truncated_mcap_yields_complete_messages(tmp_path):
    from mcap.reader import make_reader

    bag = tmp_path / 'full'
    expected = write_bag(bag, n=200, chunk_size=2048)
    mcap_file = bag / 'full_0.mcap'
    data = mcap_file.read_bytes()
    cut = int(len(data) * 0.6)
    with mcap_file.open('rb') as f:
        chunks = make_reader(f).get_summary().chunk_indexes
    complete = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut]
    assert 0 < len(complete) < len(chunks)
    last_time = max(c.message_end_time for c in complete)
    want = [e for e in expected if e[1] <= last_time]

    cut_bag = tmp_path / 'cut'
    cut_bag.mkdir()
    (cut_bag / 'metadata.yaml').write_bytes((bag / 'metadata.yaml').read_bytes())
    (cut_bag / 'full_0.mcap').write_bytes(data[:cut])

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        with BagReader(cut_bag) as r:
            got = list(r.messages())
            again = list(r.messages(enc.TOPIC_IMU))
            assert r.truncated
            assert r.count() == len(want)
            assert r.topics() == dict(enc.TOPICS)
    trunc = [w for w in caught if issubclass(w.category, BagTruncatedWarning)]
    assert len(trunc) == 1
    assert str(cut_bag) in str(trunc[0].message)
    assert len(got) == len(want)
    for (t, ts, m), (t2, ts2, m2) in zip(want, got):
        assert (t, ts) == (t2, ts2)
        assert norm(m) == norm(m2)
    assert len(again) == sum(1 for e in want if e[0] == enc.TOPIC_IMU)

    with pytest.raises(TruncatedBagError):
        BagReader(cut_bag, strict=True)


@pytest.mark.parametrize('compression', ['zstd', 'lz4', 'none'])
def test_unfinalized_partial_dir_is_recoverable(tmp_path, compression):
    """What SIGKILL leaves behind: mcap without summary and no metadata.yaml."""
    w = BagWriter(tmp_path / 'k', chunk_size=1024, compression=compression)
    h = w.add_topic(enc.TOPIC_CLOCK, enc.CLOCK)
    for i in range(300):
        w.write(h, i, enc.make_clock(i))
    inner = tmp_path / '.k.partial' / 'k_0'
    with pytest.warns(BagTruncatedWarning):
        with BagReader(inner) as r:
            ts = [t for _, t, _ in r.messages()]
    assert r.truncated
    assert 0 < len(ts) <= 300 and ts == list(range(len(ts)))
    w.close()
    with BagReader(tmp_path / 'k') as r:
        assert r.count() == 300 and not r.truncated


def test_not_a_bag(tmp_path):
    empty = tmp_path / 'empty'
    empty.mkdir()
    with pytest.raises(NotABagError, match='empty') as err:
        BagReader(empty)
    assert str(empty) in str(err.value)

    text = tmp_path / 'notes.txt'
    text.write_text('this is not a bag\n' * 20)
    with pytest.raises(NotABagError) as err:
        BagReader(text)
    assert str(text) in str(err.value)

    missing = tmp_path / 'missing'
    with pytest.raises(NotABagError) as err:
        BagReader(missing)
    assert str(missing) in str(err.value)

    junk_dir = tmp_path / 'junk'
    junk_dir.mkdir()
    (junk_dir / 'metadata.yaml').write_text('hello: [')
    with pytest.raises(NotABagError) as err:
        BagReader(junk_dir)
    assert str(junk_dir) in str(err.value)


# --- rclpy interop and the empty-array finding ---------------------------------

def test_rclpy_empty_float64_array_finding():
    """rclpy pads a trailing empty float64[]; strict rosbags decoding rejects it."""
    ser = rclpy_or_skip()
    from rosbags.serde import SerdeError
    from sensor_msgs.msg import JointState
    from saq_sweep.io.bags import deserialize_cdr

    m = JointState(name=['a', 'b', 'c'], position=[1.0, 2.0, 3.0], velocity=[4.0, 5.0, 6.0])
    raw = ser.serialize_message(m)
    with pytest.raises(SerdeError, match='size mismatch'):
        enc.TYPESTORE.deserialize_cdr(raw, enc.JOINT_STATE)
    lenient = deserialize_cdr(enc.TYPESTORE, raw, enc.JOINT_STATE)
    assert list(lenient.position) == [1.0, 2.0, 3.0] and len(lenient.effort) == 0
    m.effort = [7.0, 8.0, 9.0]  # filled arrays: strict decoding is fine
    full = enc.TYPESTORE.deserialize_cdr(ser.serialize_message(m), enc.JOINT_STATE)
    assert list(full.effort) == [7.0, 8.0, 9.0]


def test_write_raw_rclpy_bytes_decode_with_both_readers(tmp_path):
    ser = rclpy_or_skip()
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64MultiArray, MultiArrayDimension

    js_empty = JointState(name=['sprung'], position=[0.1], velocity=[0.2])  # empty effort
    js_empty.header.stamp.sec = 3
    js_full = JointState(name=list(enc.JOINT_NAMES), position=[1.0, 2.0, 3.0],
                         velocity=[4.0, 5.0, 6.0], effort=[7.0, 8.0, 9.0])
    arr = Float64MultiArray(data=[3.0, 0.0, 250.0, 4.0])
    arr.layout.dim = [MultiArrayDimension(label=enc.DAMPER_CMD_LABEL, size=4, stride=4)]
    bag = tmp_path / 'raw'
    with BagWriter(bag) as w:
        hj = w.add_topic(enc.TOPIC_JOINT_STATES, enc.JOINT_STATE)
        hd = w.add_topic(enc.TOPIC_DAMPER_CMD, enc.FLOAT64_ARRAY)
        w.write_raw(hj, 1, ser.serialize_message(js_empty))
        w.write_raw(hj, 2, ser.serialize_message(js_full))
        w.write_raw(hd, 3, ser.serialize_message(arr))
    want = [norm(js_empty), norm(js_full), norm(arr)]
    with BagReader(bag) as r:
        got = [norm(m) for _, _, m in r.messages()]
    assert got == want
    assert [norm(m) for _, _, m in read_with_mcap(bag / 'raw_0.mcap')] == want


def test_saq_messages_decode_with_rosbags_mcap_and_rclpy(tmp_path):
    """What SAQ writes (encode_* helpers) decodes strictly everywhere."""
    ser = rclpy_or_skip()
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import Float64MultiArray, String

    rclpy_types = {enc.CLOCK: Clock, enc.JOINT_STATE: JointState, enc.IMU: Imu,
                   enc.FLOAT64_ARRAY: Float64MultiArray, enc.STRING: String}
    for topic, _t, msg in sample_messages(3):
        msgtype = enc.TOPICS[topic]
        raw = bytes(enc.TYPESTORE.serialize_cdr(msg, msgtype))  # memoryview -> bytes
        via_rclpy = ser.deserialize_message(raw, rclpy_types[msgtype])
        assert norm(via_rclpy) == norm(msg)
        back = ser.serialize_message(via_rclpy)  # rclpy bytes of filled messages
        assert norm(enc.TYPESTORE.deserialize_cdr(back, msgtype)) == norm(msg)


# --- SIGINT in a child process -----------------------------------------------------

CHILD = textwrap.dedent('''
    import signal, sys, time
    # a test run started in the background of a non-interactive shell ignores SIGINT,
    # and children inherit that: restore Python's KeyboardInterrupt
    signal.signal(signal.SIGINT, signal.default_int_handler)
    from saq_sweep.io.bags import BagWriter
    from saq_sweep.io import encoding as enc
    with BagWriter(sys.argv[1]) as bag:
        h = bag.add_topic(enc.TOPIC_CLOCK, enc.CLOCK)
        i = 0
        while True:
            bag.write(h, i * 1000, enc.make_clock(i * 1000))
            i += 1
            if i == 50:
                print('ready', flush=True)
            time.sleep(0.0005)  # a paced producer (not synchronisation): SIGINT lands mid-write
''')


def test_sigint_child_leaves_finalized_bag(tmp_path):
    bag = tmp_path / 'sigint'
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(SRC)] + ([os.environ['PYTHONPATH']] if os.environ.get('PYTHONPATH') else [])))
    proc = subprocess.Popen([sys.executable, '-c', CHILD, str(bag)], env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines: queue.Queue[str] = queue.Queue()
    threading.Thread(target=lambda: lines.put(proc.stdout.readline()), daemon=True).start()
    try:
        line = lines.get(timeout=60)
    except queue.Empty:
        proc.kill()
        pytest.fail(f'child never became ready: {proc.communicate()[1]}')
    assert line.strip() == 'ready', proc.communicate()[1] if proc.poll() is not None else line
    proc.send_signal(signal.SIGINT)
    try:
        _out, err = proc.communicate(timeout=60)
    except subprocess.TimeoutExpired:
        proc.kill()
        raise
    assert 'KeyboardInterrupt' in err
    assert not (tmp_path / '.sigint.partial').exists()
    info = yaml.safe_load((bag / 'metadata.yaml').read_text())['rosbag2_bagfile_information']
    with BagReader(bag) as r:
        assert not r.truncated
        ts = [t for _, t, _ in r.messages()]
    assert len(ts) >= 50 and len(ts) == info['message_count']
    assert ts == [i * 1000 for i in range(len(ts))]


# --- encoding ----------------------------------------------------------------------

def test_encoding_contract():
    with pytest.raises(TypeError):
        enc.TOPICS['/x'] = 'y'  # immutable
    js = enc.encode_joint_states(5, [1, 2, 3], [4, 5, 6])
    assert list(js.name) == ['sprung', 'unsprung', 'base']
    assert len(js.effort) == 3 and list(js.effort) == [0.0, 0.0, 0.0]
    with pytest.raises(ValueError):
        enc.make_joint_state(0, ['a', 'b'], [1.0])
    with pytest.raises(ValueError):
        enc.make_float64_array('x', [])
    with pytest.raises(ValueError):
        enc.encode_damper_cmd(7)
    meas = enc.encode_measurements_from_state(0, [0.3, 0.1, 0.05], [1.0, 0.25, 0.0])
    assert list(meas.name) == list(enc.MEASUREMENT_NAMES)
    assert np.allclose(meas.position, [0.2, 0.05, 0.75])
    imu = enc.make_imu(2_500_000_001, 3.5)
    assert (imu.header.stamp.sec, imu.header.stamp.nanosec) == (2, 500_000_001)
    assert imu.orientation_covariance[0] == -1 and imu.linear_acceleration.z == 3.5
    label, data = enc.decode_float64_array(enc.encode_damper_cmd(enc.DamperMode.FAIL_SAFE, seq=9))
    assert label == enc.DAMPER_CMD_LABEL and data == (-1.0, 0.0, 0.0, 9.0)
    seg = enc.decode_segment(enc.encode_segment('end', 4, 12.5, 0.02, 'aborted'))
    assert seg == {'event': 'end', 'index': 4, 'omega_rad_s': 12.5,
                   'amplitude_m': 0.02, 'status': 'aborted'}
    assert enc.stamp_to_ns(enc.stamp(1_234_567_890_123)) == 1_234_567_890_123

"""Throughput of ``saq_sweep.analysis.report.analyze_bag`` against rosbags' raw read rate.

Builds (once, cached) an SAQ-layout bag with >= 1 M messages -- 1 kHz samples on
/clock, /saq/joint_states, /saq/imu, /saq/measurements, /saq/damper_cmd plus
excitation and segment markers, 8 frequencies of a linear passive quarter car --
then times, in the same run and alternately:

(a) raw: ``rosbags.highlevel.AnyReader`` iterating the messages of the topics
    ``analyze_bag`` reads (``bagdata.wanted_topics``: every topic but /clock, which is
    20 % of this bag's messages) and deserializing them (``reader.deserialize``), and
(b) ``analyze_bag`` on the same bag (default SAQ mapping),

and prints messages/s of both (the messages each one reads, the same
``analyze_bag``'s ``messages_read`` counts, / wall time) and the ratio.
Target: (b) >= 50 % of (a).

    PYTHONPATH=src/saq_plant:src/saq_controller:src/saq_sweep \\
        .venv/bin/python benchmarks/bench_report.py [--steps 200000] [--repeat 2] [--bag-dir DIR]
"""
from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

M1, M2, K1, K2 = 240.0, 36.0, 16000.0, 160000.0
C = 2 * 0.25 * math.sqrt(K1 / M1) * M1
A = 0.01
OMEGAS = (3.0, 6.0, 10.0, 20.0, 40.0, 70.0, 100.0, 150.0)


def _response(w: float) -> tuple[complex, complex]:
    k = 1j * w * C + K1
    mat = np.array([[-M1 * w * w + k, -k], [-k, -M2 * w * w + k + K2]])
    x1, x2 = np.linalg.solve(mat, np.array([0.0, K2 * A]))
    return complex(x1), complex(x2)


def build_bag(path: Path, steps: int) -> int:
    from saq_sweep.io import encoding as enc
    from saq_sweep.io.bags import BagWriter

    per_seg = steps // len(OMEGAS)
    n = 0
    with BagWriter(path) as bag:
        h = {t: bag.add_topic(t, ty) for t, ty in enc.TOPICS.items()}
        cmd = enc.encode_damper_cmd(enc.DamperMode.NORMAL, C, 0.0, 0)
        for k, w in enumerate(OMEGAS):
            x1c, x2c = _response(w)
            tau = np.arange(per_seg) * 1e-3
            e = np.exp(1j * w * tau)
            x1, x2, x3 = np.imag(x1c * e), np.imag(x2c * e), A * np.sin(w * tau)
            v1, v2, v3 = np.imag(1j * w * x1c * e), np.imag(1j * w * x2c * e), A * w * np.cos(w * tau)
            acc = np.imag(-w * w * x1c * e)
            for i in range(per_seg):
                t_ns = 1_000_000_000 + (k * per_seg + i) * 1_000_000
                if i == 0:
                    bag.write(h[enc.TOPIC_EXCITATION], t_ns, enc.encode_excitation(w, A, k, 0.0))
                    bag.write(h[enc.TOPIC_SEGMENT], t_ns, enc.encode_segment('start', k, w, A))
                    n += 2
                x = (x1[i], x2[i], x3[i])
                xd = (v1[i], v2[i], v3[i])
                bag.write(h[enc.TOPIC_CLOCK], t_ns, enc.make_clock(t_ns))
                bag.write(h[enc.TOPIC_JOINT_STATES], t_ns,
                          enc.encode_joint_states(t_ns, x, xd, (C * (xd[0] - xd[1]), 0.0, 0.0)))
                bag.write(h[enc.TOPIC_IMU], t_ns, enc.encode_imu(t_ns, acc[i]))
                bag.write(h[enc.TOPIC_MEASUREMENTS], t_ns, enc.encode_measurements_from_state(t_ns, x, xd))
                bag.write(h[enc.TOPIC_DAMPER_CMD], t_ns, cmd)
                n += 5
                if i == per_seg - 1:
                    bag.write(h[enc.TOPIC_SEGMENT], t_ns, enc.encode_segment('end', k, w, A))
                    n += 1
    return n


def raw_read(path: Path, topics: set[str]) -> int:
    """Read and deserialize every message of ``topics``; returns how many."""
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore

    n = 0
    with AnyReader([path], default_typestore=get_typestore(Stores.ROS2_JAZZY)) as reader:
        deser = reader.deserialize
        conns = [c for c in reader.connections if c.topic in topics]
        for conn, _t, raw in reader.messages(connections=conns):
            deser(raw, conn.msgtype)
            n += 1
    return n


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--steps', type=int, default=200_000, help='1 kHz steps (5 messages each)')
    ap.add_argument('--repeat', type=int, default=2, help='timed passes of each reader (best kept)')
    ap.add_argument('--bag-dir', type=Path, default=Path(tempfile.gettempdir()) / 'saq_bench_report')
    args = ap.parse_args()

    from saq_sweep.io.bags import BagReader
    from saq_sweep.analysis.bagdata import wanted_topics
    from saq_sweep.analysis.mapping import TopicMapping
    from saq_sweep.analysis.report import analyze_bag

    bag = args.bag_dir / f'saq_{args.steps}'
    if not bag.exists():
        t0 = time.perf_counter()
        n = build_bag(bag, args.steps)
        print(f'built {bag}: {n} messages in {time.perf_counter() - t0:.1f} s')
    topics = set(wanted_topics(TopicMapping.saq_default()))
    with BagReader(bag) as r:
        total = r.count()
        present = topics & set(r.topics())
        read = sum(r.count(t) for t in present)
    size = sum(f.stat().st_size for f in bag.iterdir())
    print(f'bag: {bag} ({total} messages, {read} on the {len(present)} topics analyze_bag reads, '
          f'{size / 2**20:.0f} MiB, cpus={os.cpu_count()})')
    assert total >= 1_000_000 or args.steps < 200_000, total
    with open(next(bag.glob('*.mcap')), 'rb') as f:  # page cache warm-up
        while f.read(1 << 24):
            pass

    best_raw = best_an = math.inf
    for _ in range(args.repeat):
        t0 = time.perf_counter()
        n_raw = raw_read(bag, topics)
        best_raw = min(best_raw, time.perf_counter() - t0)
        t0 = time.perf_counter()
        rep = analyze_bag(bag)
        best_an = min(best_an, time.perf_counter() - t0)
    assert n_raw == read == rep.messages_read, (n_raw, read, rep.messages_read)
    raw_rate, an_rate = read / best_raw, read / best_an
    print(f'(a) rosbags raw read + deserialize: {best_raw:7.2f} s  {raw_rate:10.0f} msg/s')
    print(f'(b) analyze_bag:                    {best_an:7.2f} s  {an_rate:10.0f} msg/s '
          f'({rep.messages_read} decoded, {len(rep.segments)} segments, '
          f'{sum(q.converged for q in rep.segments)} converged)')
    print(f'ratio (b)/(a): {an_rate / raw_rate:.1%} (target >= 50 %)')
    return 0


if __name__ == '__main__':
    raise SystemExit(main())

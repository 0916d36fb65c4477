"""saq_sweep.runs.forkmap: the pooled map equals the serial map, in order, and fails loudly."""

from __future__ import annotations

import os

import pytest

from saq_sweep.runs.forkmap import fork_map


def _square_with_pid(x: int) -> tuple[int, int]:
    import time

    time.sleep(0.02)  # simulated work (not synchronisation): the tasks spread over the workers
    return x * x, os.getpid()


def test_results_in_order_and_computed_by_several_processes():
    items = list(range(23))
    offset = 7
    out = fork_map(lambda x: _square_with_pid(x + offset), items, jobs=3)  # a closure: cloudpickle
    assert [v for v, _ in out] == [(x + offset) ** 2 for x in items]
    pids = {pid for _, pid in out}
    assert os.getpid() not in pids and 2 <= len(pids) <= 3


def test_serial_fallback_and_more_jobs_than_items():
    assert fork_map(lambda x: -x, [1, 2], jobs=1) == [-1, -2]
    assert fork_map(lambda x: -x, [1, 2], jobs=8) == [-1, -2]
    assert fork_map(lambda x: -x, [], jobs=4) == []


def test_a_worker_exception_is_raised_in_the_parent():
    def boom(x: int) -> int:
        if x == 5:
            raise ValueError(f"omega: bad value {x}")
        return x

    with pytest.raises(ValueError, match="omega: bad value 5"):
        fork_map(boom, list(range(8)), jobs=4)  # 5 is in a child's share (5 % 4 = 1)
    with pytest.raises(ValueError, match="omega: bad value 5"):
        fork_map(boom, list(range(8)), jobs=5)  # ... and here in the parent's (5 % 5 = 0)


def test_fork_imap_yields_in_order_as_results_come():
    import time

    from saq_sweep.runs.forkmap import fork_imap

    def slow_first(x: int) -> tuple[int, int]:
        if x == 0:
            time.sleep(0.3)  # simulated slow work (not synchronisation): item 0 finishes last
        return x * x, os.getpid()

    got = list(fork_imap(slow_first, list(range(9)), jobs=3))
    assert [v for v, _ in got] == [x * x for x in range(9)]
    assert 2 <= len({pid for _, pid in got}) <= 3  # the workers, none of them this process
    assert all(pid != os.getpid() for _, pid in got)
    assert list(fork_imap(lambda x: -x, [1, 2], jobs=1)) == [-1, -2]
    assert list(fork_imap(lambda x: -x, [], jobs=4)) == []


def test_fork_imap_reraises_and_reaps_its_workers():
    from saq_sweep.runs.forkmap import fork_imap

    def boom(x: int) -> int:
        if x == 5:
            raise ValueError("five")
        return x

    it = fork_imap(boom, list(range(8)), jobs=3)
    got = []
    with pytest.raises(ValueError, match="five"):
        for v in it:
            got.append(v)
    assert got == list(range(len(got))) and len(got) <= 5
    # stopping early shuts the pool down: none of its workers is left (other children
    # of this process, e.g. multiprocessing's resource tracker, are not the pool's)
    import multiprocessing

    it = fork_imap(lambda x: x, list(range(50)), jobs=2)
    assert next(it) == 0
    assert len(multiprocessing.active_children()) == 2
    it.close()
    assert multiprocessing.active_children() == []

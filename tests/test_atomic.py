"""Atomic outputs: a failed write leaves neither a partial file nor a temporary."""

from __future__ import annotations

import os

import pytest

from saq_plant.shared.atomic import atomic_path, write_atomic


def test_write_then_replace_and_permissions(tmp_path) -> None:
    target = tmp_path / "out" / "run.yaml"
    write_atomic(target, "a: 1\n")
    write_atomic(target, b"a: 2\n")
    assert target.read_text() == "a: 2\n"
    umask = os.umask(0)
    os.umask(umask)
    assert os.stat(target).st_mode & 0o777 == 0o666 & ~umask
    assert sorted(p.name for p in target.parent.iterdir()) == ["run.yaml"]


def test_failure_leaves_old_content_and_no_temporary(tmp_path) -> None:
    target = tmp_path / "plot.png"
    write_atomic(target, b"old")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_bytes(b"half")
            raise RuntimeError("interrupted")
    assert target.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["plot.png"]

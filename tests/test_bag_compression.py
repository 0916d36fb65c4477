"""Compressed bags from the commands that record: ``saq sweep --engine graph
--bag-compression``, the sweep node's ``bag_compression`` parameter (the writer's own
round trip: ``tests/test_bagio.py``)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

GRAPH = ["sweep", "--engine", "graph", "--law", "passive", "--preset", "chalasani", "--omega", "20:30:2"]


def saq(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def chunk_compressions(mcap_file: Path) -> set[str]:
    from mcap.reader import make_reader

    with mcap_file.open("rb") as f:
        return {c.compression for c in make_reader(f).get_summary().chunk_indexes}


@pytest.mark.parametrize("flag", [None, "lz4", "none"])
def test_graph_sweep_records_compressed_bag(tmp_path, flag):
    out = tmp_path / "out"
    proc = saq(*GRAPH, *(["--bag-compression", flag] if flag else []), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    want = flag or "zstd"
    bag = out / "bag"
    assert chunk_compressions(bag / "bag_0.mcap") == {"" if want == "none" else want}
    run = yaml.safe_load((out / "run.yaml").read_text())
    assert run["graph"]["bag_compression"] == want
    assert "bag_compression" not in run["options"]  # a resume may record with another one
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert (info["compression_format"], info["compression_mode"]) == ("", "")
    assert info["custom_data"] == {"mcap_chunk_compression": want}
    from rosbags.highlevel import AnyReader

    with AnyReader([bag]) as r:
        assert r.message_count == run["graph"]["messages_recorded"] > 0
        assert sum(1 for _ in r.messages()) == r.message_count


def test_bad_bag_compression_is_one_line_and_writes_nothing(tmp_path):
    out = tmp_path / "out"
    proc = saq(*GRAPH, "--bag-compression", "gzip", "--out", str(out))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "--bag-compression" in lines[0], proc.stderr
    assert not out.exists()


def test_demo_has_the_flag():
    proc = saq("demo", "--help")
    assert proc.returncode == 0 and "--bag-compression" in proc.stdout


def test_sweep_node_parameter(ros_context, tmp_path):
    from rclpy.parameter import Parameter
    from saq_sweep.nodes.sweep import SweepNode

    with pytest.raises(ValueError, match=r"^bag_compression: must be one of zstd, lz4, none \(got 'gzip'\)$"):
        SweepNode(context=ros_context, parameter_overrides=[Parameter("bag_path", value=str(tmp_path / "b")),
                                                            Parameter("bag_compression", value="gzip")])
    assert not any(tmp_path.iterdir())
    node = SweepNode(context=ros_context, parameter_overrides=[Parameter("bag_path", value=str(tmp_path / "b")),
                                                               Parameter("bag_compression", value="lz4")])
    try:
        assert node.get_parameter("bag_compression").value == "lz4"
    finally:
        node.destroy_node()
    assert chunk_compressions(tmp_path / "b" / "b_0.mcap") <= {"lz4"}


def test_sweep_node_bad_parameter_one_line():
    exe = os.path.join(os.path.dirname(sys.executable), "sweep")
    if not os.path.exists(exe):
        pytest.skip("console scripts not installed")
    r = subprocess.run([exe, "--ros-args", "-p", "bag_path:=/nonexistent/b", "-p", "bag_compression:=gzip"],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert lines == ["sweep: error: bag_compression: must be one of zstd, lz4, none (got 'gzip')"], r.stderr

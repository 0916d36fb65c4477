"""``saq replay-check``: the controller node on the shipped synthetic type 4 rig bag,
against the damper setting the bag recorded (``saq_sweep.analysis.replaycheck``)."""

from __future__ import annotations

import csv
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
BAG = ROOT / "bags" / "rig_synthetic" / "synthetic_type4_firm_soft"
MAPPING = ROOT / "bags" / "rig_mapping.yaml"


def saq(*args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "saq_sweep.cli", *args], capture_output=True, text=True,
                          timeout=timeout)


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


def test_valve_model_waits_for_each_move():
    from saq_sweep.analysis.replaycheck import valve_states

    t = np.arange(10) * 0.1
    cmd = np.array([0, 1, 0, 0, 0, 1, 1, 1, 1, 1], dtype=float)
    # 0.25 s per move: the move to 1 (t 0.1) ends at 0.35 (seen at 0.4); the command is 0 by
    # then, so the valve moves back (0.4 -> 0.65, seen at 0.7) and on to 1 (0.7 -> 0.95).
    assert valve_states(t, cmd, 0.25).tolist() == [0, 0, 0, 0, 1, 1, 1, 0, 0, 0]
    assert valve_states(t, cmd, 0.0).tolist() == cmd.tolist()


def test_replay_check_type4_bag_with_and_without_filter(tmp_path):
    out = tmp_path / "check"
    proc = saq("replay-check", str(BAG), "--mapping", str(MAPPING), "--law", "type4",
               "--input-filter", "0", "--input-filter", "2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    for name in ("replay_check_filter_0hz.csv", "replay_check_filter_2hz.csv", "commands.csv",
                 "replay_check.yaml", "replay_check.png"):
        assert (out / name).stat().st_size > 0, name
    raw, filt = rows(out / "replay_check_filter_0hz.csv"), rows(out / "replay_check_filter_2hz.csv")
    assert len(raw) == len(filt) == 10  # the bag's ten frequencies
    f = [float(r["frequency_hz"]) for r in raw]
    sw_raw = [float(r["switches_per_period_command"]) for r in raw]
    sw_filt = [float(r["switches_per_period_command"]) for r in filt]
    # Unfiltered, the noisy condition function chatters at the low frequencies.
    assert sw_raw[0] > 50
    # The 2 Hz input filter: the law's ~4 switches per period from 0.5 Hz up.
    for fi, s in zip(f, sw_filt):
        if fi >= 0.45:
            assert s <= 4.5, (fi, s)
    assert all(a >= b for a, b in zip(sw_raw, sw_filt))
    # The unfiltered controller with the 180 ms valve reproduces the recorded setting
    # where the signals dominate the noise (0.8-1.3 Hz: 88-94 % of samples).
    for r in raw:
        if 0.75 < float(r["frequency_hz"]) < 1.35:
            assert float(r["agreement_valve"]) > 0.8, r
    info = yaml.safe_load((out / "replay_check.yaml").read_text())
    assert [x["input_filter_hz"] for x in info["runs"]] == [0.0, 2.0]
    assert info["switch_time_s"] == 0.18


def test_mapping_without_damper_mode_is_one_line(tmp_path):
    m = yaml.safe_load(MAPPING.read_text())
    del m["damper_mode"]
    bad = tmp_path / "m.yaml"
    bad.write_text(yaml.safe_dump(m))
    out = tmp_path / "out"
    proc = saq("replay-check", str(BAG), "--mapping", str(bad), "--law", "type4", "--out", str(out))
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and "damper_mode" in lines[0], proc.stderr
    assert not out.exists()


@pytest.mark.parametrize("args, word", [
    (["--law", "type4"], "--mapping"),
    (["--law", "type4", "--mapping", str(MAPPING), "--input-filter", "-1"], "input-filter"),
])
def test_bad_input_one_line(tmp_path, args, word):
    out = tmp_path / "out"
    proc = saq("replay-check", str(BAG), *args, "--out", str(out))
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and word in lines[0], proc.stderr
    assert not out.exists()

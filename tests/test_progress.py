"""Progress of long commands (``saq_sweep.runs.progress_bar``): a tqdm bar on a terminal
(checked under a pseudo-terminal), plain lines otherwise."""

from __future__ import annotations

import io
import os
import pty
import select
import subprocess
import sys

from saq_sweep.runs import progress_bar
from saq_sweep.runs.progress_bar import Progress


def test_plain_lines_at_each_tenth_without_a_terminal(monkeypatch):
    monkeypatch.setattr(progress_bar, "QUIET_S", 0.0)
    buf = io.StringIO()
    with Progress(40, "job", stream=buf, terminal=False) as bar:
        for i in range(40):
            bar.step(f"item {i}")
    lines = buf.getvalue().splitlines()
    assert len(lines) == 10
    assert lines[0].startswith("job: 4/40 (10 %) item 3,") and "ETA" in lines[0]
    assert lines[-1].startswith("job: 40/40 (100 %) item 39,")


def test_a_short_run_without_a_terminal_stays_quiet():
    buf = io.StringIO()
    with Progress(5, "job", stream=buf, terminal=False) as bar:
        for _ in range(5):
            bar.step()
    assert buf.getvalue() == ""


def test_saq_sweep_shows_a_bar_on_a_terminal(tmp_path):
    """stderr on a pseudo-terminal: tqdm draws its bar (the percentage and the '|'
    frame), with the unit ω and the frequency just finished."""
    master, slave = pty.openpty()
    proc = subprocess.Popen([sys.executable, "-m", "saq_sweep.cli", "sweep", "--law", "type4", "--omega", "1:150:12",
                             "--jobs", "1", "--out", str(tmp_path / "o")], stdout=subprocess.DEVNULL, stderr=slave)
    os.close(slave)
    chunks = []
    while True:
        ready, _, _ = select.select([master], [], [], 60.0)
        if not ready:
            break
        try:
            data = os.read(master, 4096)
        except OSError:  # the child closed the terminal
            break
        if not data:
            break
        chunks.append(data)
    assert proc.wait(timeout=60) == 0
    os.close(master)
    text = b"".join(chunks).decode(errors="replace")
    assert "saq sweep type4" in text and "%|" in text and "ω" in text, text[-500:]

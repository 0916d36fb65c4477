"""``saq damper-fit --out DIR`` through a subprocess (PYTHONPATH inherited)."""

from __future__ import annotations

import re
import subprocess
import sys

PNGS = ('fig_A7_firm.png', 'fig_A8_normal.png', 'fig_A9_soft.png')


def saq(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, '-m', 'saq_sweep.cli', *args],
                          capture_output=True, text=True, timeout=300)


def test_damper_fit_writes_report_and_figures(tmp_path):
    out = tmp_path / 'fit'
    p = saq('damper-fit', '--out', str(out))
    assert p.returncode == 0, p.stderr
    # the Table A.4 comparison, with numbers and the reading verdict
    assert 'Table A.4' in p.stdout
    assert re.search(r"VERDICT: the data support the '(as_printed|swapped)' reading of Table A\.4 "
                     r'\(pooled RMS \d+\.\d N vs \d+\.\d N', p.stdout), p.stdout
    for mode in ('firm', 'normal', 'soft'):
        assert re.search(rf'^{mode}\s+extension\s+free\s+[-\d.]+\s+[-\d.]+', p.stdout, re.M)
    text = (out / 'damper_fit.txt').read_text(encoding='utf-8')
    assert 'VERDICT' in text and 'pooled' in text
    for name in PNGS:
        f = out / name
        assert f.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
        assert f.stat().st_size > 10_000, (name, f.stat().st_size)
    assert sorted(x.name for x in out.iterdir()) == sorted(('damper_fit.txt',) + PNGS)


def test_damper_fit_refuses_non_empty_out(tmp_path):
    out = tmp_path / 'fit'
    out.mkdir()
    (out / 'keep.txt').write_text('x')
    p = saq('damper-fit', '--out', str(out))
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith('saq damper-fit: error: '), p.stderr
    assert 'not empty' in lines[0]
    assert sorted(x.name for x in out.iterdir()) == ['keep.txt']

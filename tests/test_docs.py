"""The documentation site (issue 25): it builds with ``mkdocs build --strict`` (a broken
link, a missing page or anchor, an unknown marker, or a results marker whose file is
missing fails it), the README stays short, and the performance page's numbers come from
``benchmarks/results/`` rather than from the keyboard.  No ROS graph is started: the build
only imports SAQ's modules (docs/hooks/generate.py)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
RESULTS = ROOT / "benchmarks" / "results"
RESULTS_MARKER = re.compile(r"<!--\s*results:\s*([A-Za-z0-9_.\-]+)\s*-->")
#: A measured quantity typed by hand: a number followed by a time unit, a ratio sign, a
#: percentage or a size (``12 ms``, ``3.5 µs``, ``1.89×``, ``40 %``, ``14.2 MB``).
HAND_TYPED = re.compile(r"(?<![\w.])\d+(?:[.,]\d+)?\s*(?:ms|µs|us|ns|s|min|h|×|x|%|kB|MB|GB)(?![\w/])")


def _prose(markdown: str) -> str:
    """``markdown`` without HTML comments (markers), fenced code blocks and code spans."""
    text = re.sub(r"<!--.*?-->", " ", markdown, flags=re.S)
    text = re.sub(r"^(```|~~~).*?^\1[^\n]*$", " ", text, flags=re.S | re.M)
    return re.sub(r"`[^`\n]*`", " ", text)


@pytest.mark.timeout(120)
def test_mkdocs_build_strict_passes(tmp_path: Path) -> None:
    mkdocs = Path(sys.executable).with_name("mkdocs")
    if not mkdocs.exists():
        pytest.fail(f"{mkdocs} is missing: mkdocs is in requirements.txt (bash scripts/setup_env.sh installs it)")
    proc = subprocess.run([str(mkdocs), "build", "--strict", "--site-dir", str(tmp_path / "site")], cwd=ROOT,
                          capture_output=True, text=True, timeout=110, env={**os.environ, "NO_MKDOCS_2_WARNING": "1"})
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-6000:]
    for page in ("index", "cli", "laws", "ros-interface", "performance", "modules"):
        assert (tmp_path / "site" / f"{page}.html").is_file(), page


def test_readme_is_at_most_300_lines() -> None:
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 300, f"README.md has {len(lines)} lines; the rest belongs in docs/"


def test_every_results_marker_names_an_existing_results_file() -> None:
    markers = [(page.name, name) for page in sorted(DOCS.glob("*.md"))
               for name in RESULTS_MARKER.findall(page.read_text(encoding="utf-8"))]
    assert markers, "no results marker in docs/*.md: the performance page should include benchmarks/results/"
    missing = [f"{page}: {name}" for page, name in markers if not (RESULTS / f"{name}.json").is_file()]
    assert not missing, f"results markers without benchmarks/results/<name>.json: {missing}"


def test_performance_page_has_no_hand_typed_measurement() -> None:
    source = (DOCS / "performance.md").read_text(encoding="utf-8")
    found = sorted(set(m.group(0) for m in HAND_TYPED.finditer(_prose(source))))
    assert not found, (f"docs/performance.md types measured numbers by hand: {found}; have a benchmark write them "
                       "to benchmarks/results/ and include the file with a results marker")


def test_the_hand_typed_check_would_catch_one() -> None:
    assert HAND_TYPED.search(_prose("the sweep took 0.53 s, a 1.46× gain"))
    assert HAND_TYPED.search(_prose("recording costs 2–16 % of the period"))
    assert not HAND_TYPED.search(_prose("40 frequencies of 1–150 rad/s at 1 kHz; `--repeat 3` <!-- results: x_1s -->"))

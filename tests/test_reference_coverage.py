"""Every registry law and every damper model has an independent reference, and
``benchmarks/TOLERANCES.md`` says so truly (issue 29, must-show 1).

The table under "## Independent references" in TOLERANCES.md lists one row per law of
the registry (``tests/test_independent_reference.py``) and per damper-model group
(``tests/test_reference_friction.py``: the Table A.4 settings, capacity scaling, guide
friction): the reference, the number of points, the worst difference observed and the
bar.  This test fails when a law or a Table A.4 setting has no reference entry, when a
row names an entry the tests do not have, or when a row's points or bar differ from the
test's own -- so no new law or model can skip the reference, and the table stays true.
"""

from __future__ import annotations

import re
from pathlib import Path

import test_independent_reference as laws_ref
import test_reference_friction as models_ref
from saq_controller.laws import LAWS
from saq_plant.model.dampers import NISSAN_300ZX

TOLERANCES = Path(__file__).resolve().parents[1] / "benchmarks" / "TOLERANCES.md"
HEADING = "## Independent references"
COLUMNS = ["entry", "kind", "reference", "points", "observed (worst)", "bar", "test"]


def reference_rows() -> dict[tuple[str, str], dict[str, str]]:
    """The rows of the table under ``HEADING``, by (kind, entry)."""
    text = TOLERANCES.read_text(encoding="utf-8")
    assert HEADING in text, f"{TOLERANCES.name} has no {HEADING!r} section"
    lines = text.split(HEADING, 1)[1].splitlines()
    table = [ln for ln in lines[: next((i for i, ln in enumerate(lines) if ln.startswith("## ")), len(lines))]
             if ln.startswith("|")]
    header = [c.strip() for c in table[0].strip("|").split("|")]
    assert header == COLUMNS, header
    rows = {}
    for ln in table[2:]:
        cells = [c.strip() for c in ln.strip("|").split("|")]
        row = dict(zip(COLUMNS, cells))
        key = (row["kind"], row["entry"])
        assert key not in rows, f"row {key} twice"
        rows[key] = row
    return rows


def test_every_law_and_damper_model_has_a_reference_row() -> None:
    rows = reference_rows()
    assert {kind for kind, _ in rows} <= {"law", "model"}, rows.keys()
    laws = {e for kind, e in rows if kind == "law"}
    models = {e for kind, e in rows if kind == "model"}
    assert laws == set(LAWS), ("laws without a row", set(LAWS) - laws, "rows without a law", laws - set(LAWS))
    assert models == set(models_ref.GROUPS), (set(models_ref.GROUPS) ^ models)
    used = {s for spec in models_ref.GROUPS.values() for s in spec[1:3]}
    assert set(NISSAN_300ZX) <= used, f"Table A.4 settings without a reference: {set(NISSAN_300ZX) - used}"
    assert any(spec[3] for spec in models_ref.GROUPS.values()), "no guide-friction reference"
    assert any(spec[4] < 1.0 for spec in models_ref.GROUPS.values()), "no capacity-scaling reference"


def test_each_row_states_the_tests_points_and_bar() -> None:
    for (kind, entry), row in reference_rows().items():
        if kind == "law":
            points, bar = len(laws_ref.POINTS[entry]), laws_ref.BARS[entry]
            assert row["test"] == "test_independent_reference", row
        else:
            points, bar = len(models_ref.GROUPS[entry][6]), models_ref.GROUPS[entry][5]
            assert row["test"] == "test_reference_friction", row
        assert int(row["points"]) == points, (entry, row["points"], points)
        assert float(row["bar"]) == bar, (entry, row["bar"], bar)
        observed = float(re.match(r"[0-9.e+-]+", row["observed (worst)"]).group(0))
        # The bar is 3-15x what was observed (TOLERANCES.md's rule; round-off-level up to 20x).
        assert 3.0 <= bar / observed <= 20.0, (entry, observed, bar)

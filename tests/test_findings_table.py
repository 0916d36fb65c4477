"""The findings table of ``saq figures`` (§3.7, §4.6, §5.2, §4.4) as a regression test.

Each verdict is computed by an explicit rule from numbers SAQ computes (see
``saq_sweep.thesis.findings``); this test pins the verdicts of the full-resolution inputs, so
that a change in the physics or numerics that flips a statement flips a test, not just a
line of the report.  Every finding that is not an agreement must carry its reason.
"""

from __future__ import annotations

import pytest

from saq_sweep.thesis.findings import compute_findings

#: With test_findings.py on one xdist worker: the shared ``finding_inputs`` is computed once.
pytestmark = pytest.mark.xdist_group("findings")

EXPECTED = {
    "lockup": "agrees",
    "type1_phi": "agrees",
    "type3_phi": "agrees",
    "accel_natural": "agrees",
    "type1_best_n1": "agrees",
    "type3_best_mid": "agrees",
    "type2s_compromise": "disagrees",
    "type2_unstable": "partly",
    "type3_alpha_gt1": "partly",  # issue 14: no growth, but no stable periodic orbit below ω_n1 (|μ| >= 1)
    "susp_deflection": "partly",
    "tire_deflection": "agrees",
    "zero_finder": "disagrees",
    "rig_single_peak": "agrees",
    "rig_2dof": "agrees",  # from rest (issue 14): type 4 at full capacity shows one peak (from the passive start, two)
    "rig_accel_order": "agrees",
    "rig_type4_vs_soft": "partly",
    "rig_susp": "partly",
    "rig_tire": "agrees",
    "exp_correlation": "n/a",
    "switching_limit": "partly",
    "vehicle_type4": "partly",
}


@pytest.fixture(scope="module")
def findings(finding_inputs):
    return {f.id: f for f in compute_findings(finding_inputs)}


@pytest.mark.timeout(1200)
def test_every_finding_has_its_pinned_verdict(findings) -> None:
    assert set(findings) == set(EXPECTED)
    got = {k: f.verdict for k, f in findings.items()}
    assert got == EXPECTED


def test_disagreements_are_explained_and_backed_by_numbers(findings) -> None:
    for f in findings.values():
        if f.verdict != "n/a":
            assert f.numbers, f.id
        if f.verdict in ("partly", "disagrees", "n/a"):
            assert len(f.reason) > 20, f.id

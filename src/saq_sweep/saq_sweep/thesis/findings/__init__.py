"""The thesis' findings (§3.7, §4.6, §5.2) checked against SAQ's numbers.

Every ``Finding`` quotes a statement of the thesis, lists the numbers SAQ computes that
bear on it, and gets a verdict -- ``agrees`` / ``partly`` / ``disagrees`` -- from an
explicit rule applied to those numbers (the rule is part of the finding).  Statements
that need data SAQ does not have (the measured responses of Chapter 4) are ``n/a``;
those that need the graph engine (``saq_sweep.nodes.graph``) are ``pending`` while it is not
importable.

Inputs are named sweeps / steady states (``required_inputs()`` gives their keys; the
figure runner computes them in parallel together with the figure sweeps and shares the
cache).  Most Chapter 3 checks use *probe* sweeps at frequencies placed relative to the
coupled natural frequencies w_n1, w_n2 (Table 3.1: 7.78 and 69.96 rad/s):

* ``low``  (0.15, 0.3, 0.5, 0.7) w_n1   -- "lower frequencies"
* ``n1``   (0.85, 1, 1.18) w_n1         -- "at the sprung-mass natural frequency" (max over these)
* ``mid``  4 points log-spaced 2 w_n1 .. w_n2 / 2   -- "between the natural frequencies" (geometric mean)
* ``n2``   (0.85, 1, 1.18) w_n2         -- "at the unsprung-mass natural frequency" (max)
* ``high`` (1.6, 2.5) w_n2
"""

from __future__ import annotations

from saq_sweep.thesis.findings.inputs import Finding, required_inputs, compute_inputs, LongRunKey, SWITCH_TIME_S, GRAPH_RIG_HZ, GraphRigKey, T3_15_BAND, T3_1_BAND, T3_BAND, VERDICTS
from saq_sweep.thesis.findings.measures import phi_sign_changes, FindingFn, band_value, count_true, interp_at, mean_in_band, n_peaks, needs_inputs, nmax, rounded, spike_ratio, time_fraction
from saq_sweep.thesis.findings.chapter3 import f_accel_natural, f_lockup, f_susp, f_tire, f_type1_best_n1, f_type1_phi, f_type2_unstable, f_type2s_compromise, f_type3_alpha_gt1, f_type3_best_mid, f_type3_phi, f_zero_finder
from saq_sweep.thesis.findings.chapter4 import f_correlation, f_rig_2dof, f_rig_accel_order, f_rig_single_peak, f_rig_susp, f_rig_tire, f_rig_type4_vs_soft, f_switching_limit, f_vehicle
from saq_sweep.thesis.findings.report import FINDINGS, compute_findings, write_report

__all__ = ["Finding", "FINDINGS", "required_inputs", "compute_inputs", "compute_findings", "write_report", "LongRunKey", "phi_sign_changes", "SWITCH_TIME_S"]

"""Bilinear fits of the measured Nissan 300ZX damper characteristics.

Source: Rengarajan (1991), Appendix 1 ("Experimental evaluation of damping
characteristics of the shock absorber") and section 4.2 / Table 4.1 (which
defers the damping values "C" to Appendix 1).

* Tables A.1, A.2, A.3 give, for the firm, normal and soft modes, the peak
  damper force on the extension and compression strokes at 11 excitation
  frequencies (0.1-15 Hz, 12.7 mm peak-to-peak harmonic input) together with
  the piston velocity computed from the input displacement and frequency.
  The measured force "represents the net force realized in the shock absorber
  including the forces due to the seal friction and gas spring" (App. 1).
* Table A.4 gives bilinear damping coefficients with a break velocity, in a
  "COMPRESSION" and an "EXTENSION" section whose coefficient labels (C_e under
  COMPRESSION, C_c under EXTENSION) contradict the headings.
* Figs. A.7-A.9 compare the measured force-velocity relation with the
  manufacturer's curves; :func:`plot_damper_characteristics` redraws them
  from the tabulated data with our fit and the Table A.4 law.

The bilinear law (continuous at the break velocity ``vb``) is::

    F(v) = F0 + c1 * v                        for v <= vb
    F(v) = F0 + c1 * vb + c2 * (v - vb)       for v >  vb

with ``F0 = 0`` for the Table A.4 law and for ``fit_bilinear(...,
through_origin=True)``. Velocities and forces are magnitudes (>= 0) on each
stroke; the sign convention is only applied when plotting.

This module has no ROS dependency (numpy/scipy/matplotlib only).
"""

from __future__ import annotations

from saq_sweep.thesis.damper_fit.tables import BilinearFit, BilinearLaw, BilinearTable, ComparisonResult, EXCITATION_P2P_M, FIGURE_OF_MODE, MODES, MeasuredDamper, ParamDiff, READINGS, STROKES, StrokeComparison, TABLE_OF_MODE, load_measured, load_table_a4
from saq_sweep.thesis.damper_fit.fitting import compare_with_table, fit_bilinear, law_errors
from saq_sweep.thesis.damper_fit.output import format_fit_report, main, plot_damper_characteristics

__all__ = []

"""The clairvoyant semi-active optimum on a road, and the bracket around it (issue 28).

How good can a semi-active damper be on a given road?  The literature answers with an
optimal-control benchmark: the damper-force trajectory that is best for a stated
objective with full knowledge of the road, restricted to what a semi-active damper can
do (Poussot-Vassal, Spelta, Sename, Savaresi & Dugard 2012, "Survey and performance
evaluation on some automotive semi-active suspension control methods: a comparative
study on a single-corner model", Annu. Rev. Control 36(1):148-160, §4: the "optimal"
clairvoyant controller between the passive and the active optimum).

* ``objectives``: the named weightings of J (comfort, road-holding, the LQR laws').
* ``problem``: ``BoundProblem`` -- the car (any preset), the road (``saq_plant.model.road``
  profile at a speed: the base linear between samples, as the exact engine's ``ride``),
  the objective, the working-space and force limits and the semi-active set (a viscous
  range ``c(t)`` in ``[c_min, c_max]``); its exact re-simulation (Van Loan) and the best
  constant damper.
* ``periodic``: the periodic semi-active limit under a harmonic base.
* ``receding``: long roads by receding horizon.
* ``nlp``: the transcription (trapezoidal collocation on the road's samples, ``substeps``
  intervals each, ``c`` piecewise constant) solved by IPOPT through CasADi; the active
  optimum (the same problem with the force free: a convex QP); warm starts from every
  law's own ride; the grid check; ``bound_on_road``, ``bounds_on_roads``.

Plain Python, no rclpy.  CasADi is imported only when a bound is computed.
"""

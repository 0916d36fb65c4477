"""Design search over a law's gains (``saq design``): Pareto fronts of sweep and road
metrics, run serially or on Dask distributed.  Plain Python, no ROS.

* ``problem``: the gain space, metrics, constraints and one design's evaluation;
* ``execute``: where designs run (serial, ``LocalCluster``, a ``tcp://`` scheduler);
* ``table``: ``designs.csv`` appended as designs finish, read back by ``--resume``;
* ``pareto``: dominance and a design's distance to a front;
* ``search``: the loop and the result; ``plots``: the figures.
"""

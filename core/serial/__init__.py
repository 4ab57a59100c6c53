"""Serial robots: D-H and chain kinematics, conventions, and the exact combination check.

The serial paper (serial-robot-tolerances-similarity): forward kinematics (Eqs. 1-4), the
exhaustive check of every deviation combination at the survey poses (Eqs. 5-6, Fig. 10), the
parameter Jacobian and its linear bounds, and the Monte Carlo of a tolerance set.
"""

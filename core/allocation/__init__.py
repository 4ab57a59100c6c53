"""Allocation of tolerances: the first GRG allocation, the auto-fix, cost models and ISO 286.

Serial paper §III.II (Eq. 7, the reciprocal-power cost), Fig. 2 and §VI.IV (narrowing where a
combination fails), and the same allocation repeated over the workspace.
"""

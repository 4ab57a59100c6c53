"""A general optimiser that knows nothing about robots: the generalized reduced gradient method.

Nothing in this package imports the rest of :mod:`robotol.core` but :mod:`robotol.core.progress`.
"""

"""Plots: Qt-free builders (:mod:`app.plots.draw`, :mod:`app.plots.contributions`) and the canvas."""

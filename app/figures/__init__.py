"""Figures without Qt: the matplotlib builders the window, the report and the CLI share."""

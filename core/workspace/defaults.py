"""The workspace verification's defaults, defined once (no numpy: the CLI's help reads them).

:mod:`robotol.core.workspace.search` uses them and re-exports them; the window, the CLI and the
workbook export take them from there or from here.
"""

from __future__ import annotations

#: Random poses the screen of ``find_worst_pose`` draws.
DEFAULT_SAMPLES = 100_000
#: Seed of the random poses (the screen; the map's other joints): the same study, the same result.
DEFAULT_SEED = 0
#: Grid points per axis of the accuracy map.
DEFAULT_MAP_STEPS = 41
#: Joints (from 1) the accuracy map shows unless asked otherwise: the shoulder and the elbow.
DEFAULT_MAP_JOINTS = (2, 3)

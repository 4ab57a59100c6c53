"""The bounds every input must respect before anything is allocated for it.

Project files, workbooks, the window's cells and the Python API all pass through the same
validators (the model's ``__post_init__``, :mod:`robotol.core.io.bounded_json`,
the workbook reader), so whatever loads can be checked, saved and exported. The limits are
generous for real robots and small enough that no input can make RoboTol allocate gigabytes.
"""

from __future__ import annotations

#: Joints of one serial robot.
MAX_JOINTS = 64
#: Survey poses of one study.
MAX_POSES = 10_000
#: Robots of one project (a sample and its family).
MAX_ROBOTS = 256
#: Levels per toleranced parameter of an exact check (2 = corners, 3 = the paper's).
MAX_LEVELS = 1_000
#: Largest per-pose combination budget a project may set (the default is 2·10^8).
MAX_COMBINATION_BUDGET = 10**10
#: Encoder counts per revolution.
MAX_ENCODER_COUNTS = 2**40
#: Equal divisions m of Eq. 7.
MAX_DIVISIONS = 100_000
#: Size of a project file read from disk, bytes (checked before it is read: a 32 MB document
#: within :data:`MAX_JSON_VALUES` parses in about a second and 200 MB).
MAX_PROJECT_BYTES = 32 * 2**20
#: Values (counted as the commas and colons of the text, before parsing) of a project document:
#: 64 joints × 10,000 survey poses are 640,000; parsed, each costs about 32 bytes.
MAX_JSON_VALUES = 2_000_000
#: Objects and arrays (counted as ``{`` and ``[``, before parsing); each costs about 100 bytes.
MAX_JSON_CONTAINERS = 400_000
#: Nesting depth of a project document (objects and arrays).
MAX_NESTING = 32
#: Digits of an integer in a project document (a float beyond ±1e308 is refused anyway).
MAX_INTEGER_DIGITS = 20
#: Characters of a name or note.
MAX_TEXT = 100_000
#: Characters of a chain joint's name (a URDF joint name).
MAX_JOINT_NAME = 100

# ---- Physical plausibility: a value beyond these is a typing or file error, never a robot

#: Largest length anywhere in a robot or a study (D-H d and a, chain origins, tool point,
#: prismatic joint values and ranges, transform translations, the permitted radius), mm:
#: 10 km, far beyond any robot, far below where arithmetic overflows.
MAX_LENGTH_MM = 1e7
#: Largest angle of a geometry parameter (theta, alpha, beta, roll, pitch, yaw), rad.
MAX_ANGLE_RAD = 1e3
#: Largest revolute joint value or range end, rad (about 160 turns of a continuous joint).
MAX_JOINT_ANGLE_RAD = 1e3
#: Smallest permitted radius, mm (a picometre; 1e-320 is a denormal, not a requirement).
MIN_RADIUS_MM = 1e-9
#: The lowest project file version there is (versions count from 1; ``true`` is not one).
MIN_FILE_VERSION = 1

"""RoboTol's numerical core: domain model, kinematics, checks, allocation, file formats.

Nothing here imports Qt. Units are millimetres and radians throughout.
"""

from core.progress import Cancelled, ProgressCallback, report, wrap_progress

__all__ = ["Cancelled", "ProgressCallback", "report", "wrap_progress"]

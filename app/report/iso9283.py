"""How a serial verdict reads in the terms of ISO 9283 (robot performance criteria and test methods).

ISO 9283 states a robot's accuracy as the difference between a commanded pose and the
poses the robot attains, split into a position part and an orientation part, beside
separate criteria for repeatability, path following and other effects. RoboTol's
serial figures are a design-side counterpart of the first of these: the deviation of
the attained pose from the command that the toleranced geometry alone can cause, at
the worst combination of the deviations. :func:`iso9283_text` says so in words, with
orientation only for a requirement that sets an orientation limit.
"""

from __future__ import annotations

__all__ = ["iso9283_text"]


def iso9283_text(orientation: bool) -> str:
    """The report's ISO 9283 paragraph; ``orientation``: a requirement sets an orientation limit."""
    figures = ("the distance of the tool point from its nominal position and the angle of the tool "
               "frame's rotation away from its nominal orientation" if orientation else
               "the distance of the tool point from its nominal position")
    part = ("the position and the orientation parts of what ISO 9283 calls pose accuracy"
            if orientation else "the position part of what ISO 9283 calls pose accuracy")
    tail = ("" if orientation else
            " The orientation part is not assessed here, since no orientation limit is set.")
    return (
        f"Relation to ISO 9283: the figures of the serial verdicts — {figures} — are the deviation "
        "of the pose the robot attains from the pose it is commanded to that the toleranced "
        f"geometry alone causes. They correspond to {part}, with two differences: they are "
        "computed from the drawing's tolerances at their worst combination, not measured on a "
        "built robot as the mean over repeated approaches, so they bound what any robot made to "
        "these tolerances can show rather than state what one robot shows; and the command is "
        "taken as the nominal kinematics, with no controller in between. They leave out the rest "
        "of what a measured figure holds or ISO 9283 states separately: pose repeatability (the "
        "scatter of repeated approaches to one pose), compliance and deflection under load and "
        "gravity, thermal drift, backlash, the effects of the controller, its calibration and its "
        f"compensation, and path accuracy and the other criteria of motion along a trajectory.{tail}")

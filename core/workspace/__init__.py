"""The workspace: what a verdict covers beyond the survey poses.

The search for the worst pose over the joint ranges, the accuracy map, the linear and box
bounds, and the certificate (a proven upper bound of the error over the whole joint-range box),
with the scope that says which of them a verdict rests on.
"""

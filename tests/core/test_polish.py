"""core.optimize.polish.polish_maximum against closed-form maxima, inside its box."""

from __future__ import annotations

import numpy as np
import pytest

from robotol.core.optimize.polish import polish_maximum


def test_reaches_an_interior_maximum():
    centre = np.array([0.3, -0.2, 0.7])
    result = polish_maximum(lambda x: -float(np.sum((x - centre) ** 2)), np.zeros(3), -np.ones(3),
                            np.ones(3), max_evaluations=400)
    assert result.x == pytest.approx(centre, abs=1e-4)
    assert result.value == pytest.approx(0.0, abs=1e-7)


def test_a_maximum_outside_the_box_ends_on_its_face_and_never_leaves_it():
    seen = []

    def objective(x):
        seen.append(x.copy())
        return -float((x[0] - 3.0) ** 2 + (x[1] + 0.5) ** 2)

    result = polish_maximum(objective, np.array([0.0, 0.0]), np.array([-1.0, -1.0]),
                            np.array([1.0, 1.0]), max_evaluations=300)
    assert result.x == pytest.approx([1.0, -0.5], abs=1e-4)
    points = np.array(seen)
    assert (points >= -1.0).all()
    assert (points <= 1.0).all()


def test_never_worse_than_the_start_and_fixed_sides_stay():
    def bumpy(x):
        return float(np.cos(12 * x[0]) + np.cos(12 * x[1]))

    start = np.array([0.0, 0.5])
    result = polish_maximum(bumpy, start, np.array([-1.0, 0.5]), np.array([1.0, 0.5]),
                            max_evaluations=50)
    assert result.value >= bumpy(start)
    assert result.x[1] == 0.5
    assert result.evaluations <= 50 + 60  # one line search may run past the count


def test_zero_evaluations_return_the_clipped_start():
    result = polish_maximum(lambda x: float(x[0]), np.array([5.0]), np.array([0.0]), np.array([1.0]),
                            max_evaluations=0)
    assert result.x.tolist() == [1.0]
    assert result.evaluations == 1

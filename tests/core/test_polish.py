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
    # One Nelder–Mead run flattens its simplex on the face x0 = 1 and stops at the corner (1, -1):
    # the restart from the best point on the boundary walks the face to (1, -0.5).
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


def test_the_first_simplex_is_scipys_own_with_edges_of_step_of_each_side():
    """Oracle: the geometry of the first n + 1 points evaluated (the start, then one move per side).

    A side whose move would leave the box is reflected inside by scipy (2 · upper − (x + step));
    a zero-width side is held and gets no vertex.
    """
    seen = []

    def objective(x):
        seen.append(x.copy())
        return -float(np.sum(x ** 2))

    lower, upper = np.array([-1.0, 0.0, 2.0, -4.0]), np.array([1.0, 10.0, 2.0, 0.0])
    start = np.array([0.2, 9.8, 2.0, -3.0])
    polish_maximum(objective, start, lower, upper, max_evaluations=30, step=0.07)
    side = upper - lower
    expected = [start]
    for k in (0, 1, 3):
        vertex = start.copy()
        vertex[k] += 0.07 * side[k]
        if vertex[k] > upper[k]:
            vertex[k] = 2 * upper[k] - vertex[k]
        expected.append(vertex)
    assert np.array(seen[:4]) == pytest.approx(np.array(expected), abs=1e-12)


def test_the_budget_holds_but_for_one_simplex_step():
    """Oracle: counting the calls; a shrink step evaluates at most one point per free side."""
    calls = []

    def bumpy(x):
        calls.append(1)
        return float(np.sum(np.cos(9 * x)) - 0.1 * np.sum(x ** 2))

    for budget in (1, 7, 40, 120):
        calls.clear()
        result = polish_maximum(bumpy, np.full(5, 0.31), -np.ones(5), np.ones(5),
                                max_evaluations=budget, xtol=1e-12, ftol=0.0)
        assert result.evaluations == len(calls)
        assert budget + 1 <= len(calls) <= budget + 1 + 5
        assert result.value >= float(np.sum(np.cos(9 * np.full(5, 0.31))) - 0.1 * 5 * 0.31 ** 2)


def test_the_same_inputs_give_the_same_point_and_a_bad_step_is_refused():
    def objective(x):
        return -float(np.sum((x - 0.4) ** 2) + abs(x[0] - x[1]))

    runs = [polish_maximum(objective, np.zeros(3), -np.ones(3), np.ones(3), max_evaluations=90)
            for _ in range(2)]
    assert runs[0].x.tolist() == runs[1].x.tolist()
    assert runs[0].evaluations == runs[1].evaluations
    for step in (0.0, -0.1, 0.6):
        with pytest.raises(ValueError, match="step must lie in"):
            polish_maximum(objective, np.zeros(3), -np.ones(3), np.ones(3), step=step)

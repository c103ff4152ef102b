"""The side view's model: distances between contours (analytic cases) and the gaps it draws."""

from __future__ import annotations

import numpy as np
import pytest

from ttvs.articulation import shape
from ttvs.kernel.sagittal import GAP_COLUMNS, distance, gaps, geometry
from ttvs.types import ARTICULATOR_COLUMNS


def test_distance_analytic_cases():
    a = np.array([[0.0, 0.0], [10.0, 0.0]])
    assert distance(a, a + [0.0, 2.0]) == pytest.approx(2.0)
    assert distance(a, np.array([[5.0, 3.0], [12.0, 3.0]])) == pytest.approx(3.0)
    assert distance(a, np.array([[12.0, 0.0], [15.0, 4.0]])) == pytest.approx(2.0)  # end to end
    assert distance(a, np.array([[5.0, -1.0], [5.0, 1.0]])) == 0.0  # crossing
    sq = np.array([[0.0, 0.0], [4.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    assert distance(sq, sq * 0.25 + 1.0, closed=True) == 0.0  # one inside the other
    assert distance(sq, sq + [6.0, 0.0], closed=True) == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("name", "column"),
    [("b", None), ("f", "lip_teeth_gap_mm"), ("d", "tongue_tip_gap_mm"),
     ("z", "tongue_tip_gap_mm"), ("zh", "tongue_tip_gap_mm"), ("j", "tongue_blade_gap_mm"),
     ("g", "tongue_dorsum_gap_mm"), ("coda_n", "tongue_tip_gap_mm"),
     ("coda_ng", "tongue_dorsum_gap_mm")],
)  # fmt: skip
def test_a_contact_target_is_drawn_as_contact(name, column):
    if column is None:  # b: the lips' outlines touch
        g = geometry(shape(name))
        assert distance(g["upper_lip"], g["lower_lip"], closed=True) == 0.0
        return
    assert gaps(shape(name))[0, GAP_COLUMNS.index(column)] == 0.0


@pytest.mark.parametrize(
    ("name", "column", "tol"),
    [("d", "tongue_tip_gap_mm", 0.15), ("z", "tongue_tip_gap_mm", 0.05),
     ("zh", "tongue_tip_gap_mm", 0.05), ("f", "lip_teeth_gap_mm", 0.05),
     ("j", "tongue_blade_gap_mm", 0.35), ("g", "tongue_dorsum_gap_mm", 0.2)],
)  # fmt: skip
def test_the_drawn_gap_follows_the_target(name, column, tol):
    """Measured 1-3 mm gaps: the tip and lips within 0.15 mm of their target; the blade and the
    dorsum, whose smooth surface bulges between its control points, within 0.35 mm."""
    j = ARTICULATOR_COLUMNS.index(column)
    for gap in (1.0, 2.0, 3.0):
        row = shape(name).copy()
        row[j] = gap
        assert gaps(row)[0, GAP_COLUMNS.index(column)] == pytest.approx(gap, abs=tol)


def test_a_fricative_channel_is_drawn_open():
    """x's blade channel (0.7 mm) and s's tip groove (0.8 mm) are not drawn as contact."""
    assert 0.4 <= gaps(shape("x"))[0, GAP_COLUMNS.index("tongue_blade_gap_mm")] <= 1.2
    assert 0.4 <= gaps(shape("s"))[0, GAP_COLUMNS.index("tongue_tip_gap_mm")] <= 1.2

"""Stairs up: a riser felt is taken to rise as high as the last one (``edges.rise_from_tread``).

The edge memory against the stairs' geometry: forward up 5 x 5 cm stairs (edges at 0.5 and
0.8 m), the toe meets the first riser 2.5 cm above the floor and lands on its tread at 5 cm
(the tread band raises the tread's known height); then it meets the second riser 3.1 cm
above the first tread (sim, traced: 1.9 cm below its top). Without the rule the ground
beyond it is the height touched (8.1 cm), with it the first tread plus the first riser's
rise (10 cm), the second tread's height; a riser touched above that keeps its touch.
"""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_walk.edges import EdgeMemory, EdgeParams

RISE = 0.05
BACK, FRONT = 0.0503, 0.1503  # Mari-2's sole: heel and toe corners from its centre [m]


def _corners(x: float, z: float) -> np.ndarray:
    """A level sole at centre x, its corners at height z: (heel, toe, heel, toe)."""
    return np.array(
        [[x - BACK, 0.07, z], [x + FRONT, 0.07, z], [x - BACK, -0.03, z], [x + FRONT, -0.03, z]]
    )


TOE = np.array([0.0, 20.0, 0.0, 20.0])  # the toe corners loaded
ALL = np.full(4, 20.0)


@pytest.mark.parametrize("touch", [0.031, 0.06])
@pytest.mark.parametrize("rule", [False, True])
def test_the_second_riser_is_taken_as_high_as_the_first(rule, touch) -> None:
    """The second riser met ``touch`` above the first tread: 3.1 cm (traced; its top 1.9 cm
    higher) or 6 cm (a higher riser: its touch is above the rise predicted and kept)."""
    memory = EdgeMemory(EdgeParams(enabled=True, tread_band=0.03, rise_from_tread=rule))
    # the first riser at x = 0.5: the toe meets it 2.5 cm above the floor (support z = 0)
    assert memory.observe(10.0, "s1", _corners(0.5 - FRONT, 0.025), TOE, np.zeros(4))
    assert memory.top == pytest.approx(0.025)
    # the landing on its tread (the support still on the floor): the tread's height known
    assert not memory.observe(11.0, "s2", _corners(0.6, RISE), ALL, np.zeros(4))
    assert memory.top == pytest.approx(RISE)
    # the second riser at x = 0.8, the support on the first tread
    assert memory.observe(20.0, "s3", _corners(0.8 - FRONT, RISE + touch), TOE, np.full(4, RISE))
    assert memory.edge == pytest.approx(0.8)
    assert memory.last_rise == pytest.approx(RISE if rule else 0.0)  # the first riser's
    expected = max(RISE + touch, 2 * RISE) if rule else RISE + touch
    assert memory.floor(0.9) == pytest.approx(expected)
    assert memory.floor(0.7) is None  # short of the edge: the support's plane


def test_rise_from_tread_is_off_by_default_and_needs_the_tread_band() -> None:
    assert not EdgeParams().rise_from_tread
    with pytest.raises(ValueError, match="rise_from_tread needs ground.edges.tread_band"):
        EdgeParams(enabled=True, rise_from_tread=True)

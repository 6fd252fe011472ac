"""Issue 12's landing on slopes (``ROBUST_LANDING``, part of ``HOLD``): slope walks with it
and with its three parameters at their previous values, against their figures.

Measured on ``sim`` with the log's figures (:mod:`hybrid_walk.metrics`: the landing speed
along the terrain's normal, the landing after the last gap of the swing foot's contact, the
touches before it as scuffs). On ``HOLD`` before ``ROBUST_SOFT4`` joined it (with its
touch the landing with the previous parameters is a soft one too: forward down 5 deg).
"""

from __future__ import annotations

from hybrid_walk.metrics import walk_figures
from hybrid_walk.scenarios import (
    HOLD,
    NO_LANDING,
    ROBUST_LANDING,
    ROBUST_SOFT4,
    hold_without,
    scenario,
    with_overrides,
)

DURATION = "6"  # three landings [s]
TARGET = 0.02  # issue 12: landing speed at most 2 cm/s


def _walk(name: str, angle: str, landing: bool):
    """``name`` (a hold preset) without ``ROBUST_SOFT4``, on a slope of ``angle`` [deg]."""
    terrain = {"terrain.kind": "slope", "terrain.angle": angle, "run.duration": DURATION}
    base = scenario(name.removesuffix("-hold"))
    s = with_overrides(base, {**hold_without(ROBUST_SOFT4), **terrain})
    assert ROBUST_LANDING.items() <= HOLD.items() and NO_LANDING.keys() == ROBUST_LANDING.keys()
    if not landing:
        s = with_overrides(s, NO_LANDING)
    result = s.execute()
    assert result.ok
    f = walk_figures(result.log, s.direction)
    landed = [st for st in f.steps if st.touchdown is not None and st.contact is not None]
    assert len(landed) == f.touchdowns == 3
    return f, landed


def test_forward_down_5_deg_lands_below_2_cm_s_with_the_landing() -> None:
    """Down 5 deg, ``forward-hold`` lands its second step at 2.2 cm/s along the slope's
    normal (heel first, the sole about 4 deg off the slope); with ``ROBUST_LANDING`` every
    landing is under 2 cm/s and no slower than 1 cm/s (the profile still lands)."""
    _, before = _walk("forward-hold", "-5", landing=False)
    assert max(st.landing_speed for st in before) > TARGET
    f, after = _walk("forward-hold", "-5", landing=True)
    assert all(0.01 < st.landing_speed <= TARGET for st in after)
    assert f.clean_steps == 3 and f.scuffed_steps == 0


def test_backward_up_5_deg_swings_clear_with_the_landing() -> None:
    """Walking backward up 5 deg (-5 deg), ``backward-hold``'s swing foot pitches heel-up
    and drags its trailing toe (a scuff before the landing); with ``ROBUST_LANDING``'s
    pitch row no swing touches the ground before it lands, and each lands under 2 cm/s."""
    f0, before = _walk("backward-hold", "-5", landing=False)
    assert f0.scuffed_steps >= 2
    f, after = _walk("backward-hold", "-5", landing=True)
    assert f.scuffed_steps == 0 and all(st.scuff_impulse == 0.0 for st in after)
    assert all(st.landing_speed <= TARGET for st in after)
    assert f.clean_steps == 3

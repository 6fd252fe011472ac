"""The step timing kept off an outward error the stance foot holds (``early_outward_inside``).

The closed form of its rule is in tests/test_capture.py (``catchable_error``); here the cell
``ROBUST_DWELL`` loses, closed loop, with ``ROBUST_DWELL2``.
"""

from __future__ import annotations

from hybrid_walk.scenarios import (
    ROBUST_CENTRE,
    ROBUST_DWELL,
    ROBUST_DWELL2,
    hold_without,
    scenario,
    with_overrides,
)

#: ``forward-hold`` without ``ROBUST_CENTRE``: ``HOLD`` as ``ROBUST_DWELL``'s lost cell was
#: measured (with the sway's centre on the footholds the cell walks: tests/test_sway_width.py).
BASE = with_overrides(scenario("forward"), hold_without(ROBUST_CENTRE))


def test_dwell2_is_dwell_with_the_rule_and_nothing_else():
    extra = {k: v for k, v in ROBUST_DWELL2.items() if k not in ROBUST_DWELL}
    assert extra == {"controller.step_adjustment.early_outward_inside": "0"}
    assert all(ROBUST_DWELL2[k] == v for k, v in ROBUST_DWELL.items())
    base = with_overrides(BASE, ROBUST_DWELL).controller
    assert base.step_adjustment.early_outward_inside is None  # off on the walks as they are


def test_dwell2_walks_the_inward_push_that_dwell_loses():
    """``forward-hold`` without ``ROBUST_CENTRE`` on sim, 45 N s at 270 deg (inward) in the
    first left single support, to 9.6 s: with ``ROBUST_DWELL`` it falls at 9.33 s (the
    single support from 6.10 s ended by the step timing at 7.42 s on an outward error of 4.0
    cm with xi 5 mm inside the left sole's outer edge; the right foot bounced off). With the
    rule that call waits until the reference's DCM xi - e passes the sole's inner edge
    (7.66 s), and the walk goes on (13 s measured)."""
    o = {
        **ROBUST_DWELL2,
        "push.impulse": "45",
        "push.direction": "270",
        "push.phase": "single",
        "push.step": "1",
        "push.stance": "left",
        "run.duration": "9.6",
    }
    r = with_overrides(BASE, o).execute()
    assert r.outcome == "ok", r.message

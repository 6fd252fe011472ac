"""Stair edges learned from the swing foot's contact, and footholds kept clear of them (issue 12).

The controller is given no terrain map. On stairs its footholds come from the clock
((6.1): the trunk reference plus an offset), so with 0.24 m strides on 0.3 m treads a
foot sooner or later lands across an edge, toe on the upper tread and heel on the lower
one, and stands on a 14 deg ramp that is not there. The edge can be felt before that:
the swing foot's toe runs into the riser (the step reflex of reactive legged
controllers, which treat a swing-leg collision as the sign of a step: Barasuol et al.,
"A reactive controller framework for quadrupedal locomotion on challenging terrain",
ICRA 2013; Focchi et al. 2020, cited in :mod:`hybrid_walk.ground`). Here a swing corner
that senses a contact force while it is above the support's ground plane by more than
``rise_min`` marks a surface there (a riser, or a higher tread): :class:`EdgeMemory`
keeps the position of the first one in each swing, and the swing target of (6.1) is
moved the least distance in the walking direction that puts the whole sole, heel to
toe, ``margin`` clear of it (:func:`clear_of_edge`): a longer step onto the tread
beyond. It is the contact-triggered form of the step-length adaptation to terrain that
capture-point walkers make with a map (Englsberger et al., "Bipedal walking control
based on capture point dynamics", IROS 2011: the step can go to any foothold the DCM
reaches, so it can be moved to a safe one).

Off by default (``controller.ground.edges.enabled = False``): the swing target is then
the one of (6.1) (with the step adjustment's shift), as before.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid_walk.checks import require_nonnegative


@dataclass(frozen=True)
class EdgeParams:
    """Edges felt by the swing foot (``controller.ground.edges.*``); off by default."""

    enabled: bool = False
    #: A swing corner touching this far above the support's plane reveals a step [m].
    rise_min: float = 0.01
    #: |sensed normal force| of a swing corner that counts as a touch [N] (on a riser the
    #: sensed z component is the friction of the corner sliding on it, either sign).
    contact_force: float = 5.0
    #: Clearance of the sole's contact span (heel to toe corners) from a known edge [m].
    margin: float = 0.04
    #: A touch beyond the known edge less than this above the height touched there is
    #: the landing on that tread, not a new riser [m] (it raises the tread's known
    #: height); 0 (default): every first touch of a swing is taken as an edge, so the
    #: toe of a foot landing on the tread marks an edge there and the next foothold
    #: moves past it, onto the next riser.
    tread_band: float = 0.0
    #: With ``tread_band``: a touch is the landing on the tread beyond the known edge only
    #: while the support still stands below that tread (its plane under the touching
    #: corners more than ``rise_min`` below the tread's known height). Once the stance
    #: foot stands on that tread, a touch ``rise_min`` above it is the next riser, met
    #: with the toe a few cm above the tread (False, default: the band applies whatever
    #: the support, so going up the second riser was read as a landing and never felt).
    tread_from_support: bool = False
    #: At the touchdown of a swing whose foothold an edge moved (clear of it, or short of
    #: a riser felt in flight), the trunk reference's x offset (the step adjuster's,
    #: ``controller.step_adjustment``) takes this share of the landed foot's distance from
    #: the clock's foothold of (6.1): the reference re-anchored to the actual footholds,
    #: as DCM walking plans its reference from the footsteps (Englsberger, Ott and
    #: Albu-Schaeffer, "Three-dimensional bipedal walking control based on divergent
    #: component of motion", T-RO 2015). Without it, after a crossing step 7 cm longer
    #: than the clock's the trunk stayed over the new stance heel and fell back when the
    #: trailing leg lifted; after a step stopped short the reference ran on past both
    #: feet. 0 (default): no re-anchoring.
    reanchor: float = 0.0
    #: The re-anchoring's rate limit [m/s]: the offset moves toward its share at most
    #: this fast (the trunk walks at 6 cm/s).
    reanchor_rate: float = 0.1
    #: A crossing swing whose sole has passed the edge (heel to toe ``margin`` / 2 beyond
    #: it: its descent onto the tread has begun, :meth:`~hybrid_walk.swing.HybridSwing`'s
    #: ``_over_edge``) stays a passed one for the rest of the swing. False (default): the
    #: swing target goes back short of the edge whenever the sole is below 0.8 of the
    #: clearance and not passed, so a foot drifting back 2 cm in its descent (5 x 5 cm
    #: stairs up: heel 0.5 cm inside the half margin, 5.6 cm above the lower tread) was
    #: pulled back to the lower tread and landed beside the stance foot (forward up on
    #: sim fell at 14.5 s). The passed state is a latched phase of the step, as the
    #: swing-phase state machines of stair-climbing controllers keep (their "over the
    #: step" phase is not left until touchdown: e.g. Kajita et al., "Biped walking
    #: pattern generation by using preview control of zero-moment point", ICRA 2003,
    #: whose stair footholds are fixed once planned).
    keep_passed: bool = False
    #: A swing that feels an edge crosses it in that same swing, as a swing across an
    #: edge known before (its sole held short of the edge until it is 0.8 of the
    #: clearance up, then over it, its descent once passed), instead of ending short of
    #: the riser. It is the step reflex as Barasuol et al. (ICRA 2013, above) make it:
    #: on a swing foot's collision the foot is lifted and the step goes on over the
    #: obstacle. False (default): the swing ends short of the edge, so a toe that met the
    #: riser at its top (5.1 cm above a 5 cm riser's foot) came down on the lip and the
    #: stance foot stood across the edge, from which the trailing leg could not lift
    #: (forward up, both plants).
    step_over: bool = False
    #: A down edge felt by the stance foot: a foot that stands across an edge with the
    #: lower level ahead (its loaded corners fit a ramp steeper than ``ground.max_slope``,
    #: :meth:`~hybrid_walk.ground.GroundEstimate.edge_plane`) bounds that edge by its
    #: corners on the lower level: the edge lies behind their far x. Every later foothold
    #: whose sole, widened by ``margin``, would span that bound is moved beyond it
    #: (:func:`clear_of_edge`), as the riser felt by the toe moves them going up; beyond
    #: the bound the swing's ground is that lower level (their height), and with
    #: ``ground.trunk_ground = lowest`` the trunk's ground is it too while a stance foot
    #: stands across (the swing leg reaches the lower tread: with the trunk held above
    #: the upper one the leg to the cleared foothold was stretched straight). It is
    #: the stance foot's contact used as the terrain sensor (Focchi et al. 2020, in
    #: :mod:`hybrid_walk.ground`) for the step-length adaptation of capture-point walking
    #: (Englsberger et al. 2011, above): without it a foot stepping down from a straddling
    #: one was placed by the clock alone, and on 5 x 5 cm stairs down three landings in a
    #: row straddled the same edge (forward down on sim: the stance foot across the third
    #: edge slid 9 cm over its lip and the walk fell at 38.5 s). The bound is the far side
    #: of where the edge can be (the sole gives no better one), so the step is the longer
    #: one. False (default): only the risers felt by the swing toe move footholds.
    down_edges: bool = False
    #: With ``down_edges``, where the edge is taken between its two bounds: ``far`` (the
    #: lower corners' far x, default: sure to be cleared, but a sole 14.5 cm across put
    #: the next foothold 12 cm past the edge and across the next one, 0.3 m on:
    #: backward down, both plants) or ``middle``: the midpoint of that bound and the
    #: near one, the far end of the corners on the upper level, the other stance foot's
    #: too when it stands loaded on that level (the estimate whose worst error over the
    #: interval is least), latched for the straddle (its near bound only grows).
    down_edge_at: str = "far"
    #: With ``down_edges``: the footholds' clearance from the down edge's estimate [m];
    #: None (default): ``margin``.
    down_margin: float | None = None
    #: A swing that crosses a known edge (its foothold cleared of it, the swing lifted
    #: before it, :meth:`EdgeMemory.foothold`) has the x row of its foot error under
    #: task-space position control at this many times the law's stiffness
    #: (``SwingState.xy_gain`` with ``xy_axes = "x"``, as the capture swing's reach,
    #: ``push_steps.reach_gain``): the foothold clear of the edge by ``margin`` is then
    #: reached, not approached. Without it (None, default) the backward crossing, under
    #: (7.8)'s x row of 0.3 (120 N/m over the backward swing's task-space law), stopped
    #: 2 cm short of its foothold 7 cm above the tread and drifted 2 cm more toward the
    #: stance foot in its descent, so its toe landed on the lip it was to clear by 4 cm
    #: (5 x 5 cm stairs, backward up, sim). A foothold placed to clear a stair edge needs
    #: its position tracked (Kajita et al., ICRA 2003: the stair footholds are followed
    #: as planned); the edge's margin is no slack for a tracking error.
    crossing_x_gain: float | None = None
    #: With ``step_over``: a riser felt in a swing is stepped over in that swing only if
    #: the foothold beyond it lies within this share of the leg's hip-to-ankle length
    #: from the swing leg's hip (:func:`within_reach`: the foothold's ankle taken at the
    #: height the riser was touched, a lower bound of the tread's, so the reach asked is
    #: the larger; decided once, when the riser is felt); farther, the swing ends short
    #: of the riser (its far end ``margin`` / 2 from it, as without ``step_over``): a
    #: step along the tread, from where the other foot's crossing, the edge now known,
    #: is shorter. Walking backward up 5 x 5 cm stairs (0.3 m treads) a foothold clear of
    #: an edge lies 0.19 m beyond it, so the feet on a tread stand 0.19-0.21 m past its
    #: near edge and the step over the next riser felt from there is 0.27-0.30 m: the
    #: swing leg reached 0.47 of its 0.49 m 4 cm above the upper tread and landed across
    #: the edge (by this measure 1.07-1.09 of the leg on sim, 1.06 on MuJoCo; the first
    #: riser, felt from the floor near it and reached, 1.015 and 0.99: ``STAIRS_BACK_UP2``
    #: takes 1.035). Ended short of the riser, the foot stands
    #: 0.23 m past the near edge, and the other foot's crossing is 0.26 m. A step bounded
    #: by the leg's reach, as the capturability steps are (Koolen et al., IJRR 2012: the
    #: step within ``l_max`` of the stance leg). None (default): every riser felt is
    #: stepped over.
    over_reach: float | None = None
    #: With ``tread_band``: a riser felt is taken to rise as high as the last one did
    #: (its known top, the height touched or the tread's once a foot landed on it, less
    #: the support's plane where it was felt): the ground beyond it at least that far
    #: above the support, not only at the height touched. The toe meets a riser below its
    #: top (forward up 5 x 5 cm stairs, ``sim``: 1.9-3.8 cm below it), and the landing
    #: profile, aimed at the height touched, met the tread that much early, at 11-12 cm/s
    #: (v_td 0.2 cm/s, ~1000 N in the first 30 ms). Stairs of one rise (a building
    #: code's; the first riser's found by touch as before); a lower tread than that is
    #: met by the landing's search below the ground (``ground.search_speed``). False
    #: (default): the height touched.
    rise_from_tread: bool = False

    def __post_init__(self) -> None:
        if self.over_reach is not None and not (
            math.isfinite(self.over_reach) and self.over_reach > 0.0
        ):
            raise ValueError(
                f"ground.edges.over_reach must be finite and > 0 or None, got {self.over_reach}"
            )
        if self.rise_from_tread and self.tread_band <= 0.0:
            raise ValueError("ground.edges.rise_from_tread needs ground.edges.tread_band > 0")
        if self.over_reach is not None and not self.step_over:
            raise ValueError("ground.edges.over_reach needs ground.edges.step_over")
        if self.crossing_x_gain is not None and not (
            math.isfinite(self.crossing_x_gain) and self.crossing_x_gain > 0.0
        ):
            raise ValueError(
                "ground.edges.crossing_x_gain must be finite and > 0 or None, "
                f"got {self.crossing_x_gain}"
            )
        if self.down_edge_at not in ("far", "middle"):
            raise ValueError(
                f"ground.edges.down_edge_at must be 'far' or 'middle', got {self.down_edge_at!r}"
            )
        if self.down_margin is not None and not (
            math.isfinite(self.down_margin) and self.down_margin >= 0.0
        ):
            raise ValueError(
                f"ground.edges.down_margin must be finite and >= 0 or None, got {self.down_margin}"
            )
        if not self.down_edges and (self.down_edge_at != "far" or self.down_margin is not None):
            raise ValueError(  # (read only for a down edge: they would do nothing)
                "ground.edges.down_edge_at and down_margin need ground.edges.down_edges"
            )
        require_nonnegative(
            self,
            "ground.edges",
            ("rise_min", "contact_force", "margin", "tread_band", "reanchor", "reanchor_rate"),
        )
        if self.reanchor > 0.0 and self.reanchor_rate <= 0.0:
            raise ValueError(
                f"ground.edges.reanchor > 0 needs ground.edges.reanchor_rate > 0, "
                f"got {self.reanchor_rate}"
            )


def clear_of_edge(
    x: float, edge: float, back: float, front: float, margin: float, direction: float = 1.0
) -> float:
    """The foot-centre x, moved along ``direction``, whose contact span clears ``edge`` [m].

    The sole touches the ground over [x - back, x + front] (its heel and toe corners,
    the foot along +x). If that span, widened by ``margin``, contains the edge, the
    centre moves on in the walking direction (+1: +x, -1: -x) until it clears it:
    to edge + margin + back (heel beyond the edge) walking forward, to
    edge - margin - front (toe before it) walking backward; otherwise ``x`` is
    returned unchanged. The step grows rather than shrinks: a shorter one would land
    the foot behind the other (no progress), and the next one would meet the edge again.
    """
    if x + front <= edge - margin or x - back >= edge + margin:
        return x
    return edge + margin + back if direction >= 0.0 else edge - margin - front


def within_reach(hip: np.ndarray, ankle: np.ndarray, leg: float) -> bool:
    """True if an ankle at ``ankle`` (3,) [m] lies within ``leg`` [m] of the hip ``hip`` (3,)."""
    return float(np.linalg.norm(np.asarray(ankle, dtype=float) - hip)) <= leg


class EdgeMemory:
    """The last edge the swing foot felt: its x [m] and the rise there [m], or None."""

    def __init__(self, params: EdgeParams | None = None) -> None:
        self.params = EdgeParams() if params is None else params
        self.edge: float | None = None  # world x of the surface felt [m]
        self.rise = 0.0  # its height above the support plane [m]
        self.top = 0.0  # its world height [m]: the ground beyond the edge is at least this
        self.side = 1.0  # +1: the surface lies at x > edge (a toe touched), -1: at x < edge
        self.swing: object = None  # the swing in which it was felt
        #: ``over_reach``: whether the swing that felt it steps over it (None: undecided).
        self.over: bool | None = None
        #: Every edge felt, (t, x, rise), for the log and tests.
        self.felt: list[tuple[float, float, float]] = []
        #: ``down_edges``: the far bound x [m] of the last down edge a stance foot stood
        #: across, or None, and the side its lower level lies on (+1: x > drop).
        self.drop: float | None = None
        self.drop_side = 1.0
        self.drop_top = 0.0  # the lower level's height, its corners' mean z [m]
        self._drop_far = 0.0  # the far bound, along drop_side [m]
        self._drop_near = 0.0  # the near bound, along drop_side [m]
        #: The walking direction (+1: +x), set by the controller: a down edge is one with
        #: its lower level ahead (a sole across an edge whose lower level lies behind
        #: stands across a riser met going up).
        self.direction = 1.0
        #: ``rise_from_tread``: the support's plane where the last edge was felt [m], and
        #: the edge's before it rise, its known top above that plane (0: none yet) [m].
        self._base = 0.0
        self.last_rise = 0.0

    def observe_drop(
        self, corners: np.ndarray, slope_x: float, other: np.ndarray | None = None
    ) -> bool:
        """Bound a down edge from a foot standing across it: corners (4, 3) [m], dz/dx.

        ``slope_x`` is the ramp fitted to the foot's loaded corners (an edge plane's,
        :attr:`~hybrid_walk.ground.GroundEstimate.straddle`): its lower level lies at
        +x if it falls along +x. The corners more than ``rise_min`` below the highest
        stand on that level, so the edge lies before the farthest of them: that x is
        the bound kept (:attr:`drop`) if that level lies ahead (:attr:`direction`),
        their mean height the level's (:meth:`drop_floor`). With ``down_edge_at =
        middle`` :attr:`drop` is the midpoint of that bound and the near one: the far
        end of the corners on the upper level and of ``other`` (the other foot's corners
        (4, 3), given when it stands loaded), if these stand on that level too.
        Returns True if one was taken (``down_edges``).
        """
        p = self.params
        if not p.down_edges or slope_x == 0.0:
            return False
        top = float(corners[:, 2].max())
        lower = corners[:, 2] < top - p.rise_min
        if not lower.any():
            return False
        side = 1.0 if slope_x < 0.0 else -1.0
        if side != self.direction:
            return False  # the lower level behind: a riser, not a down edge
        along = side * corners[:, 0]
        far = float(along[lower].max())
        near = float(along[~lower].max())
        if other is not None and abs(float(other[:, 2].max()) - top) < p.rise_min:
            near = max(near, float((side * other[:, 0]).max()))
        near = min(near, far)
        new = self.drop is None or side != self.drop_side or abs(far - self._drop_far) > p.rise_min
        self._drop_near = near if new else max(self._drop_near, near)
        self._drop_far = far
        at = far if p.down_edge_at == "far" else 0.5 * (far + self._drop_near)
        self.drop = side * at
        self.drop_side = side
        self.drop_top = float(corners[lower, 2].mean())
        return True

    def drop_floor(self, x: float) -> float | None:
        """The lower level's height [m] beyond a down edge's bound at x [m], else None.

        Beyond :attr:`drop` the ground is the level the straddling foot's lower corners
        stand on (``down_edges``): the swing's references there are taken above it, not
        above the support's plane, so a foot stepping down aims at the tread it lands on.
        """
        if self.drop is None or (x - self.drop) * self.drop_side <= 0.0:
            return None
        return self.drop_top

    def observe(
        self,
        t: float,
        swing: object,
        corners: np.ndarray,
        forces: np.ndarray,
        ground: np.ndarray,
    ) -> bool:
        """Look for a touch above the support: swing corners (4, 3), forces (4,), ground (4,).

        ``ground`` is the support's plane under each corner [m]; ``swing`` names the
        current swing (its start time). A corner whose |force| exceeds ``contact_force``
        while it is more than ``rise_min`` above its ground marks an edge at its x (the
        mean over such corners), once per swing: the first touch is the riser the toe
        runs into (at the edge), a later one may be the tread beyond it. Returns True if
        an edge was taken.
        """
        p = self.params
        touching = (np.abs(forces) > p.contact_force) & (corners[:, 2] - ground > p.rise_min)
        if not touching.any() or self.swing == swing:
            return False
        if p.tread_band > 0.0 and self.edge is not None:
            x, top = float(corners[touching, 0].mean()), float(corners[touching, 2].max())
            below = not p.tread_from_support or float(ground[touching].max()) < (
                self.top - p.rise_min
            )
            if self.floor(x) is not None and top < self.top + p.tread_band and below:
                self.top = max(self.top, top)  # the tread's height, better known
                return False  # a landing on the tread beyond the known edge, not a riser
        if p.rise_from_tread and self.edge is not None:
            self.last_rise = self.top - self._base  # the last riser's, as well as known
        self.swing = swing
        self.over = None
        self.edge = float(corners[touching, 0].mean())
        self.rise = float((corners[touching, 2] - ground[touching]).max())
        self.top = float(corners[touching, 2].max())
        self._base = float(ground[touching].max())
        if p.rise_from_tread and self.last_rise > 0.0:  # as high as the last riser rose
            self.top = max(self.top, self._base + self.last_rise)
        self.side = 1.0 if self.edge >= float(corners[:, 0].mean()) else -1.0
        self.felt.append((t, self.edge, self.rise))
        return True

    def foothold(
        self,
        x: float,
        lift_x: float,
        swing: object,
        direction: float,
        back: float,
        front: float,
        reach: tuple[np.ndarray, float, float, float] | None = None,
    ) -> tuple[float, bool]:
        """The swing target x [m] and whether the swing crosses the edge.

        ``x`` is the nominal target, ``lift_x`` the sole's x at lift-off, ``swing`` the
        current swing, ``back``/``front`` the sole's contact span behind/ahead of its
        centre [m]; ``reach`` (read with ``over_reach``): the swing leg's hip (3,), the
        sole's y, the ankle's height above the sole and the leg's hip-to-ankle length [m].
        An edge felt in this very swing ends it before the riser (the toe ``margin`` / 2
        short of it: the foot is low and near; the next swing crosses it knowing where
        it is), or with ``step_over`` crosses it (unless, with ``over_reach``, the
        foothold beyond is out of the leg's reach when first asked:
        :func:`within_reach`). Otherwise a target across the edge is moved clear of it
        (:func:`clear_of_edge`), and the swing crosses if the foot lifted before it.
        With ``down_edges``, a target across the bound of a down edge ahead
        (:meth:`observe_drop`) is first moved beyond it.
        """
        edge, side, margin = self.edge, self.side, self.params.margin
        if self.drop is not None and self.drop_side == direction:  # down_edges
            down = margin if self.params.down_margin is None else self.params.down_margin
            x = clear_of_edge(x, self.drop, back, front, down, direction)
        if edge is None or side != direction:
            return x, False
        if self.swing == swing:
            if self.params.step_over:  # over the riser felt, in this same swing
                over = clear_of_edge(x, edge, back, front, margin, direction)
                share = self.params.over_reach
                if self.over is None:  # decided once, at the first ask after the touch
                    self.over = share is None or reach is None
                    if not self.over:
                        hip, y, ankle, leg = reach
                        foot = np.array([over, y, self.top + ankle])
                        self.over = within_reach(hip, foot, share * leg)
                if self.over:
                    return over, True
            return self.short_of(back, front), False
        x = clear_of_edge(x, edge, back, front, margin, direction)
        lift_end = lift_x + (front if side > 0 else -back)  # the lifted sole's far end
        return x, side * (x - edge) > 0.0 and side * (lift_end - edge) < 0.0

    def short_of(self, back: float, front: float) -> float:
        """The foot-centre x [m] whose far end stops ``margin`` / 2 short of the edge."""
        assert self.edge is not None
        reach = front if self.side > 0 else back
        return self.edge - self.side * (reach + 0.5 * self.params.margin)

    def passed(self, x: float, back: float, front: float) -> bool:
        """True once a sole at x [m] lies wholly beyond the edge, by ``margin`` / 2."""
        assert self.edge is not None
        near = x - back if self.side > 0 else x + front
        return self.side * (near - self.edge) >= 0.5 * self.params.margin

    def floor(self, x: float) -> float | None:
        """The least ground height beyond the edge at x [m], or None on its near side.

        Beyond the edge (on the side its surface was felt) the ground is at least as
        high as the point touched: the swing's references there are taken above it.
        """
        if self.edge is None or (x - self.edge) * self.side <= 0.0:
            return None
        return self.top

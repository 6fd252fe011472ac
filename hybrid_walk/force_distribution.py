"""Contact-force distribution (4.19) under the friction pyramid (4.15)-(4.17), as a QP.

Pink-style: :func:`build_force_qp` makes a ``qpsolvers.Problem``, :func:`solve_force_qp`
solves it with any qpsolvers backend and returns a checked :class:`ForceSolution`, or
raises :class:`ForceDistributionError` with the problem attached. :class:`ForceDistributor`
does the same at every control tick with its problems built once and updated in place
(and, for Clarabel, a persistent solver whose data is updated, not rebuilt).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import qpsolvers
import scipy.sparse as sp

#: Solver statuses written to the run log.
SOLVED, FALLBACK = 0, 1


@dataclass(frozen=True)
class ForceQPParams:
    """Parameters of the force distribution.

    ``regularization`` adds ``eps/2 * ||f||^2`` to (4.19) (K' has unit entries for the
    forces, lever arms below a metre for the moments, so eps is relative): among the forces
    that best produce the wrench it picks the smallest, spread over the corners, so that
    the solution is unique (the thesis's least squares has a whole set of minimizers in
    double support, where, unlike single support (4.21), they do not all give the same
    torques). At the default 1e-6 the wrench it produces differs from the exact one by
    about 1e-5 relative; 0 is the thesis's plain least squares.
    """

    mu: float = 0.7  # Coulomb friction coefficient, Appendix A
    pyramid_scale: float = float(np.sqrt(2.0) / 2.0)  # (4.17): inner pyramid, |f_t| <= s mu f_z
    regularization: float = 1e-6
    solver: str = "clarabel"  # any name in qpsolvers.available_solvers
    tolerance: float = 1e-7  # constraint violation accepted, relative to max(1 N, max |f|)
    #: Change: each corner's planned normal force at least this [N] (0: (4.15) as written),
    #: so that the plan keeps the whole sole loaded rather than tipping it on an edge.
    min_normal_force: float = 0.0
    #: Change (issue 12): weights of (4.19)'s wrench rows, (force x, y, z [1/N], moment
    #: x, y, z [1/(N m)]) in the base frame's axes, taken about ``moment_point``; ones: the
    #: thesis's plain least squares.
    wrench_weights: tuple[float, ...] = (1.0,) * 6
    #: Where (4.19)'s moment rows are taken: "base" (the trunk frame's origin, the thesis)
    #: or "com" (the whole-body centre of mass: force and moment rows then are the rates of
    #: the linear and the centroidal angular momentum, weighed apart).
    moment_point: str = "base"

    def __post_init__(self) -> None:
        if not self.mu > 0.0:
            raise ValueError(f"friction coefficient mu must be positive, got {self.mu}")
        weights = np.asarray(self.wrench_weights, dtype=float)
        if weights.shape != (6,) or not np.all(np.isfinite(weights)) or np.any(weights <= 0):
            raise ValueError(
                f"qp.wrench_weights must be 6 finite numbers > 0, got {self.wrench_weights!r}"
            )
        if self.moment_point not in ("base", "com"):
            raise ValueError(f"qp.moment_point must be 'base' or 'com', got {self.moment_point!r}")
        if self.solver not in qpsolvers.available_solvers:
            raise ValueError(
                f"QP solver '{self.solver}' is not installed; available: "
                f"{', '.join(qpsolvers.available_solvers)}"
            )


class ForceDistributionError(RuntimeError):
    """The force QP failed or returned an invalid solution; ``problem`` is attached."""

    def __init__(self, message: str, problem: qpsolvers.Problem) -> None:
        super().__init__(message)
        self.problem = problem


@dataclass
class ForceSolution:
    """Corner forces on the robot, world-aligned [N], stacked (x, y, z) per corner."""

    forces: np.ndarray
    wrench_residual: np.ndarray  # K' f - u_E,ref [N, N m]
    solve_time: float  # [s], wall, of the solver call
    status: int = SOLVED
    build_time: float = 0.0  # [s], wall, of writing this tick's data into the problem


def weighted_rows(
    K_base: np.ndarray,
    wrench: np.ndarray,
    lever: np.ndarray,
    weights: np.ndarray,
    out: np.ndarray | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """(4.19)'s rows taken about the point ``lever`` and weighted: T K', T w.

    T = W X*, X* the dual action of the frame at r = ``lever`` (from the base origin,
    base-frame axes [m]) on wrenches, n_r = n_o - r x F; W = diag(``weights``) (6,).
    Minimizing |T (K' f - w)|^2 then trades the force rows against the moment rows about
    r, instead of about the base origin. ``out``: see :func:`row_transform`.
    """
    T = row_transform(lever, weights, out=out)
    return T @ K_base, T @ wrench


def row_transform(
    lever: np.ndarray, weights: np.ndarray, out: np.ndarray | None = None
) -> np.ndarray:
    """T = W X* of :func:`weighted_rows` (6, 6), written entry by entry.

    X* = [[I, 0], [-[r]x, I]] is ``pin.SE3(I, r).inverse().toDualActionMatrix()`` (its
    entries are +-r's or 0 and 1), each row then scaled by its weight: the same numbers
    as that product at a third of its cost (``tests/test_fast_paths.py``). ``out``: a T
    of the same weights, its lever entries rewritten in place (the rest is constant).
    """
    x, y, z = np.asarray(lever, dtype=float).tolist()
    w = np.asarray(weights, dtype=float).tolist()
    if out is None:
        out = np.zeros((6, 6))
        out.flat[::7] = w
    T = out
    T[3, 1], T[3, 2] = w[3] * z, w[3] * -y
    T[4, 0], T[4, 2] = w[4] * -z, w[4] * x
    T[5, 0], T[5, 1] = w[5] * y, w[5] * -x
    return T


#: Rows of :func:`friction_pyramid` per corner, (4.15) first, and the rows of (4.15).
PYRAMID_ROWS = 5
UNILATERAL_ROWS = slice(0, None, PYRAMID_ROWS)


def friction_pyramid(
    n_corners: int, mu: float, scale: float, min_normal: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """G f <= h for (4.15) f_z >= min_normal and (4.17) |f_x|, |f_y| <= scale mu f_z."""
    m = scale * mu
    block = np.array(
        [
            [0.0, 0.0, -1.0],
            [1.0, 0.0, -m],
            [-1.0, 0.0, -m],
            [0.0, 1.0, -m],
            [0.0, -1.0, -m],
        ]
    )
    G = np.kron(np.eye(n_corners), block)
    h = np.zeros(G.shape[0])
    h[UNILATERAL_ROWS] = -min_normal
    return G, h


def _cost(K_base: np.ndarray, wrench: np.ndarray, eps: float) -> tuple[np.ndarray, np.ndarray]:
    """P, q of 1/2 |K' f - w|^2 + eps/2 |f|^2, up to a constant."""
    P = K_base.T @ K_base
    P.flat[:: P.shape[0] + 1] += eps
    return P, -K_base.T @ wrench


def build_force_qp(
    K_base: np.ndarray, wrench: np.ndarray, params: ForceQPParams = ForceQPParams()
) -> qpsolvers.Problem:
    """Force-distribution QP (4.19) with the pyramid (4.15), (4.17).

    Args:
        K_base: K' of (4.12), 6 x 3M: the base rows of K for the corners in contact.
        wrench: u_E,ref of (4.11), in the same rows' frame as K_base.
        params: friction and regularization.

    """
    K_base = np.asarray(K_base, dtype=float)
    wrench = np.asarray(wrench, dtype=float)
    if K_base.ndim != 2 or K_base.shape[0] != 6 or K_base.shape[1] % 3:
        raise ValueError(f"K' must be 6 x 3M, got shape {K_base.shape}")
    if wrench.shape != (6,):
        raise ValueError(f"wrench must have shape (6,), got {wrench.shape}")
    if not (np.all(np.isfinite(K_base)) and np.all(np.isfinite(wrench))):
        raise ValueError("K' or the wrench is not finite")
    P, q = _cost(K_base, wrench, params.regularization)
    G, h = friction_pyramid(
        K_base.shape[1] // 3, params.mu, params.pyramid_scale, params.min_normal_force
    )
    return qpsolvers.Problem(P, q, G, h)


def check_solution(
    problem: qpsolvers.Problem, x: np.ndarray | None, tolerance: float
) -> np.ndarray:
    """Return x if it is finite and meets G x <= h to tolerance; raise otherwise."""
    if x is None or x.shape != problem.q.shape or not math.isfinite(x @ x):
        raise ForceDistributionError(f"force QP returned no valid solution: {x!r}", problem)
    # Python's max over the (finite) values: the same as ndarray.max, a third of its cost.
    scale = max(1.0, max(map(abs, x.tolist())))
    violation = max((problem.G.dot(x) - problem.h).tolist())
    if violation > tolerance * scale:
        raise ForceDistributionError(
            f"force QP solution violates the friction pyramid by {violation:.3g} N", problem
        )
    return x


def solve_force_qp(
    problem: qpsolvers.Problem, K_base: np.ndarray, wrench: np.ndarray, params: ForceQPParams
) -> ForceSolution:
    """Solve a problem of :func:`build_force_qp` with ``params.solver``; checked."""
    start = time.perf_counter()
    solution = qpsolvers.solve_problem(problem, solver=params.solver)
    elapsed = time.perf_counter() - start
    if not solution.found:
        raise ForceDistributionError(f"force QP not solved by {params.solver}", problem)
    f = check_solution(problem, solution.x, params.tolerance)
    return ForceSolution(f, K_base @ f - wrench, elapsed)


def fallback_forces(K_base: np.ndarray, wrench: np.ndarray, params: ForceQPParams) -> np.ndarray:
    """Documented fallback when the QP fails: least squares projected into the pyramid.

    The minimum-norm solution of K' f = w, each corner's normal force clipped at the
    minimum (0, (4.15), unless ``min_normal_force``) and its
    tangential force scaled into the pyramid. Feasible, but the wrench is not met exactly;
    the controller flags the tick (status ``FALLBACK``).
    """
    f = np.linalg.lstsq(K_base, wrench, rcond=None)[0].reshape(-1, 3)
    f[:, 2] = np.maximum(f[:, 2], params.min_normal_force)
    limit = params.pyramid_scale * params.mu * f[:, 2]
    f[:, 0:2] = np.clip(f[:, 0:2], -limit[:, None], limit[:, None])
    return f.ravel()


class _ClarabelQP:
    """A Clarabel solver built once for a problem size, its data updated in place.

    It solves the same QP as :func:`build_force_qp` in a sparse, lifted form that Clarabel
    factors faster (measured 170 against 250 us on the 24-force problem):
    minimize eps/2 |f|^2 + 1/2 |r|^2 subject to K' f - r = w and G f <= h.
    Without a minimum normal force, (4.15) f_z >= 0 follows from (4.17) (add
    f_x <= s mu f_z and -f_x <= s mu f_z), so its rows (``UNILATERAL_ROWS`` of
    :func:`friction_pyramid`) are left out: 9 % faster, the same solution.
    """

    def __init__(self, problem: qpsolvers.Problem, eps: float) -> None:
        import clarabel

        n = problem.P.shape[0]
        self.n = n
        P = sp.diags(np.r_[np.full(n, eps), np.ones(6)]).tocsc()
        G, h = problem.G, problem.h
        if not np.any(h[UNILATERAL_ROWS]):
            pyramid = np.arange(len(h)) % PYRAMID_ROWS != 0
            G, h = G[pyramid], h[pyramid]
        A = sp.bmat([[sp.csc_matrix(np.ones((6, n))), -sp.eye(6)], [sp.csc_matrix(G), None]])
        self.A = A.tocsc()
        rows = self.A.indices
        cols = np.repeat(np.arange(self.A.shape[1]), np.diff(self.A.indptr))
        self._K_entries = np.flatnonzero((rows < 6) & (cols < n))  # K' in column order
        self._h = h.copy()
        self._h_zero = not np.any(h)  # then b's pyramid rows stay 0 at every scale
        self._b = np.r_[np.zeros(6), h]
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        settings.presolve_enable = False  # keeps data updates allowed
        settings.chordal_decomposition_enable = False
        # Measured on Mari-2's problem: refinement doubles the time per iteration and
        # changes the residual by less than 1e-9 relative.
        settings.iterative_refinement_enable = False
        # At a reachable wrench the optimal cost is ~0: tight gaps make K' f = w to ~1e-9.
        settings.tol_gap_abs = settings.tol_gap_rel = 1e-10
        settings.tol_feas = 1e-10
        cones = [clarabel.ZeroConeT(6), clarabel.NonnegativeConeT(len(h))]
        self.solver = clarabel.DefaultSolver(P, np.zeros(n + 6), self.A, self._b, cones, settings)
        self._ok = (clarabel.SolverStatus.Solved, clarabel.SolverStatus.AlmostSolved)
        self.build_time = self.solve_time = 0.0  # [s] of the last solve

    def solve(self, K_base: np.ndarray, wrench: np.ndarray) -> np.ndarray | None:
        start = time.perf_counter()
        # Forces in units of the wrench's size (about the weight): fewer iterations.
        scale = max(1.0, max(map(abs, wrench.tolist())))  # np.abs(w).max(), on floats
        data = self.A.data
        data[self._K_entries] = K_base.ravel(order="F")
        self._b[0:6] = wrench / scale
        if not self._h_zero:
            self._b[6:] = self._h / scale
        # Values only (the pattern is fixed), as lists: Clarabel's binding reads a list in
        # 7 us, the same NumPy arrays in 17 (measured on the 24-force problem).
        self.solver.update(A=data.tolist(), b=self._b.tolist())
        built = time.perf_counter()
        solution = self.solver.solve()
        self.build_time, self.solve_time = built - start, time.perf_counter() - built
        if solution.status not in self._ok:
            return None
        return np.asarray(solution.x)[: self.n] * scale


class ForceDistributor:
    """Solves (4.19) every tick; problems per contact-set size built once, updated in place.

    With ``params.moment_point`` / ``wrench_weights`` set, the QP solves (4.19)'s rows
    taken about a point and weighted (:func:`weighted_rows`); the solution's residual is
    still in (4.11)'s own rows.
    """

    def __init__(self, params: ForceQPParams = ForceQPParams()) -> None:
        self.params = params
        self._problems: dict[int, qpsolvers.Problem] = {}
        self._clarabel: dict[int, _ClarabelQP] = {}
        self._weights = np.asarray(params.wrench_weights, dtype=float)
        #: True if the QP's rows are moved or weighted (the thesis's plain rows: False).
        self.weighted = params.moment_point != "base" or bool(np.any(self._weights != 1.0))
        self._T = row_transform(np.zeros(3), self._weights)  # the rows' T, updated per tick

    def problem(self, K_base: np.ndarray, wrench: np.ndarray) -> qpsolvers.Problem:
        """The QP of this tick, its P and q written in place."""
        n = K_base.shape[1]
        problem = self._problems.get(n)
        if problem is None:
            problem = self._problems[n] = build_force_qp(K_base, wrench, self.params)
        else:
            P, q = _cost(K_base, wrench, self.params.regularization)
            problem.P[:] = P
            problem.q[:] = q
        return problem

    def rows(
        self, K_base: np.ndarray, wrench: np.ndarray, lever: np.ndarray | None = None
    ) -> tuple[np.ndarray, np.ndarray]:
        """The rows the QP solves: (4.19)'s own, or about ``lever`` and weighted.

        ``lever`` is the point the moments are taken about with ``moment_point = "com"``:
        the whole-body CoM from the base origin, base-frame axes [m].
        """
        if not self.weighted:
            return K_base, wrench
        if self.params.moment_point == "com":
            if lever is None:
                raise ValueError("qp.moment_point 'com' needs the CoM's offset (lever) [m]")
        else:
            lever = np.zeros(3)
        return weighted_rows(K_base, wrench, lever, self._weights, out=self._T)

    def solve(
        self, K_base: np.ndarray, wrench: np.ndarray, lever: np.ndarray | None = None
    ) -> ForceSolution:
        """Checked solution; raises :class:`ForceDistributionError` on failure.

        ``lever``: see :meth:`rows`. The residual is K' f - w in (4.11)'s own rows.
        """
        if not self.weighted:
            return self._solve(K_base, wrench)
        return self._solve(*self.rows(K_base, wrench, lever), (K_base, wrench))

    def _solve(
        self,
        K_base: np.ndarray,
        wrench: np.ndarray,
        own: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> ForceSolution:
        """The QP of the rows (K_base, wrench); its residual in the rows ``own`` if given."""
        n = K_base.shape[1]
        K_own, w_own = (K_base, wrench) if own is None else own
        if self.params.solver != "clarabel":
            start = time.perf_counter()
            problem = self.problem(K_base, wrench)
            build = time.perf_counter() - start
            solution = solve_force_qp(problem, K_base, wrench, self.params)
            solution.build_time = build
            solution.wrench_residual = K_own @ solution.forces - w_own
            return solution
        # Clarabel holds its own data, updated in place; the Problem's P and q are only
        # brought up to date when a failure reports it.
        if n not in self._clarabel:
            self._clarabel[n] = _ClarabelQP(
                self.problem(K_base, wrench), self.params.regularization
            )
        qp = self._clarabel[n]
        x = qp.solve(K_base, wrench)
        try:
            f = check_solution(self._problems[n], x, self.params.tolerance)
        except ForceDistributionError as exc:
            raise ForceDistributionError(str(exc), self.problem(K_base, wrench)) from None
        return ForceSolution(f, K_own @ f - w_own, qp.solve_time, build_time=qp.build_time)

    def solve_or_fallback(
        self, K_base: np.ndarray, wrench: np.ndarray, lever: np.ndarray | None = None
    ) -> ForceSolution:
        """As :meth:`solve`, but on failure the documented :func:`fallback_forces`, flagged."""
        try:
            return self.solve(K_base, wrench, lever)
        except ForceDistributionError:
            f = fallback_forces(*self.rows(K_base, wrench, lever), self.params)
            return ForceSolution(f, K_base @ f - wrench, 0.0, status=FALLBACK)

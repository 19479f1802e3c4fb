"""The quasi-static manifold of a flexible platelet, tabulated once and interpolated spectrally.

The quasi-static shape theta*(phi) and the rotation rate Omega*(phi) depend on the orientation alone,
and both are smooth and pi-periodic (a half turn maps the body bent with theta even in s onto
itself). They are therefore found once on N equally spaced angles in [0, pi), each equilibrium
started from its left neighbour's (continuation in phi, :class:`QuasiStaticSampler`), and
interpolated by the trigonometric polynomial through those samples (:class:`TrigInterpolant`), which
converges geometrically in N for an analytic function.

Error control: the interpolant of every other sample (N/2 angles) is evaluated at the other half
and compared with the samples there. Under geometric convergence that difference is the error of the
coarser interpolant, so it bounds the error of the finer one conservatively; N is doubled (only the
new midpoints are solved) until the estimate meets the tolerance for Omega and for theta (both
absolute: Omega in units of the shear rate, theta in radians). The table is what
``[numerics] quasi_static = "tabulated"`` integrates instead of solving the equilibrium in every
right-hand-side evaluation (``"direct"``, the default and the reference the tests hold this against).

One module of a little over 400 lines: the sampler, the table, its refinement and the run's right-hand
side share the table's layout and error control, and read best together.
"""

import math
import time
from dataclasses import dataclass, field

import jax.numpy as jnp
import numpy as np
from jaxtyping import Array, Float

from dynplate.core.validation import ComputationError
from dynplate.coupled.branch import track_branch
from dynplate.coupled.coupling import CONTINUATION_START, CoupledProblem
from dynplate.dynamics.vector_field import EQUILIBRIUM_TOLERANCE, FlexibleField, FlexibleState, observe_flexible
from dynplate.numerics.chebyshev import (
    ChebyshevInterpolant,
    chebyshev_interpolant,
    chebyshev_interpolation_error,
    chebyshev_points,
)
from dynplate.numerics.trigonometric import TrigInterpolant, interpolation_error, trig_interpolant

DEFAULT_TABLE_TOLERANCE = 1e-9
# With numerics.tolerance T, a tabulated run holds its table to this share of T and the
# discretisation (chosen by Omega at phi0) to the rest.
TABLE_SHARE = 0.25
INITIAL_TABLE_POINTS = 16
MAX_TABLE_POINTS = 512
# On doubling the angles twice in a row, an unresolved estimate that does not fall below this
# fraction of the last one means the sampled manifold is not smooth.
STALL_RATIO = 0.5
# Each tabulated equilibrium is solved ten times tighter than the table's tolerance (the samples'
# own error is the floor of the interpolation error: with the trajectory's 1e-9 the estimate stalls
# at 1e-9 on the 96-node grid, with 1e-12 it reaches 8e-13), and never below 1e-12. On fine grids the
# coupled map's rounding floor, measured at 1e-11 to 1e-10 on 600-1100 surface nodes
# (vector_field.EQUILIBRIUM_TOLERANCE), bounds what a table can reach there.
SAMPLE_TOLERANCE_RANGE = (1e-12, EQUILIBRIUM_TOLERANCE)
# A new table's first shapes start from the polynomial in phi through the five nearest known states
# (paper case, 544 nodes: 1e-9 to 7e-6 off, against 7e-5 to 3e-3 by linear interpolation; 4-5 maps each).
GUESS_STATES = 5
GUESS_DISTANCE = math.pi / 8  # two steps of the phase-line march (dynplate.dynamics.trajectory_table)


def sample_tolerance(tolerance: float) -> float:
    """The equilibrium tolerance of the samples of a table held to ``tolerance``."""
    return float(np.clip(tolerance / 10, *SAMPLE_TOLERANCE_RANGE))


class NoQuasiStaticState(Exception):
    """No quasi-static shape at some orientation (message carried)."""


@dataclass
class QuasiStaticSampler:
    """Quasi-static states of one flexible scene at orientations given in ascending order, each shape
    started from a given guess or the nearest solved one on its left (the first, at phi = 0, from the
    flat shape: the compiled fixed-point iteration, else the host one, else its branch tracked in
    rigidity from 10). One compilation of the
    observation serves every angle (``equilibrium_tolerance``: see
    :class:`~dynplate.dynamics.vector_field.FlexibleField`)."""

    problem: CoupledProblem
    rigidity: float
    slip_length: float
    equilibrium_tolerance: float = EQUILIBRIUM_TOLERANCE
    found: dict[float, tuple[np.ndarray, float, float]] = field(default_factory=dict)
    _field: FlexibleField = field(init=False)
    _start: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self._field = FlexibleField(self.problem.body, tolerance=self.equilibrium_tolerance)
        flat = np.zeros(self.problem.grid.size)
        # the compiled solve from the flat shape, kept where its fixed-point iteration converged (as the
        # host iteration below would; Newton-Krylov from the flat shape could reach another branch)
        state, omega, diagnostics = self._observe(0.0, flat)
        if np.isfinite(omega) and float(diagnostics.newton) == 0.0:
            self._keep(0.0, state, omega)
            self._start = self.found[0.0][0]
            return
        first = self.problem.solve(self.rigidity, flat, 0.0, find_phi=False, omega_slope=1.0)
        if not first.converged and self.rigidity < CONTINUATION_START:
            branch = track_branch(self.problem, [self.rigidity], 0.0, 1.0, find_phi=False, slip_length=self.slip_length)
            if not branch.reached:
                raise NoQuasiStaticState(f"no quasi-static shape at phi = 0: {branch.message}")
            first = branch.final
        elif not first.converged:
            raise NoQuasiStaticState(f"no quasi-static shape at phi = 0: {first.status}")
        self._start = first.theta

    @property
    def args(self) -> tuple[Array, Array]:
        return (jnp.asarray(self.slip_length, dtype=float), jnp.asarray(self.rigidity, dtype=float))

    def sample(self, angles: np.ndarray, guesses: np.ndarray | None = None, *, fallback: bool = True) -> np.ndarray:
        """Omega at ``angles`` (ascending), solving the states not yet known, each from its row of
        ``guesses`` (angles x M) where given and finite, then (``fallback``), or else, from the known
        states on its left (:meth:`continued`)."""
        for k, phi in enumerate(float(p) for p in angles):
            if phi in self.found:
                continue
            guessed = guesses is not None and np.all(np.isfinite(guesses[k]))
            starts = (
                ([guesses[k], self.continued(phi)] if fallback else [guesses[k]]) if guessed else [self.continued(phi)]
            )
            for theta in starts:  # the given guess, then the continuation from the left
                state, omega, _ = self._observe(phi, theta)
                if np.isfinite(omega):
                    break
            else:
                floor = (
                    " (below the coupled map's rounding floor on fine grids, 1e-11 to 1e-10)"
                    if self.equilibrium_tolerance < 1e-10
                    else ""
                )
                raise NoQuasiStaticState(
                    f"no quasi-static shape found at phi = {phi:.6g} to the equilibrium "
                    f"tolerance {self.equilibrium_tolerance:g}{floor}"
                )
            self._keep(phi, state, omega)
        return np.array([self.found[float(p)][1] for p in angles])

    def _observe(self, phi: float, theta: np.ndarray):
        state, omega, diagnostics = observe_flexible(
            self._field, FlexibleState(jnp.asarray(phi, dtype=float), jnp.asarray(theta)), self.args
        )
        return state, float(omega), diagnostics

    def _keep(self, phi: float, state: FlexibleState, omega: float) -> None:
        theta = np.asarray(state.theta)
        self.found[phi] = (theta, omega, self.problem.deflection(theta))

    def continued(self, phi: float) -> np.ndarray:
        """The starting shape at ``phi``: linear extrapolation from the two nearest known states on
        its left (the nearest alone, or the phi = 0 start, where there are fewer)."""
        left = sorted(p for p in self.found if p < phi)[-2:]
        if not left:
            return self._start
        if len(left) == 1:
            return self.found[left[0]][0]
        (far, near), (theta_far, theta_near) = left, (self.found[p][0] for p in left)
        return theta_near + (phi - near) / (near - far) * (theta_near - theta_far)

    def interpolated(self, angles: np.ndarray, *, periodic: bool) -> np.ndarray | None:
        """Starting shapes at ``angles``: the polynomial in phi through the ``GUESS_STATES`` known states
        nearest each angle (``periodic``: phi modulo pi, the shape being pi-periodic), or None while
        none is known. Rows are NaN (no guess: :meth:`sample` continues from the left instead) where
        the nearest known state is more than ``GUESS_DISTANCE`` away, so that a shape far from every
        known one is reached by continuation, on its branch."""
        if not self.found:
            return None
        known = np.array(sorted(self.found))
        shapes = self.thetas(known)
        angles = np.asarray(angles, dtype=float)
        if periodic:  # reduced into [0, pi), with copies a period on either side
            known, order = np.unique(np.mod(known, math.pi), return_index=True)
            shapes = np.tile(shapes[order], (3, 1))
            known = np.concatenate([known - math.pi, known, known + math.pi])
            angles = np.mod(angles, math.pi)
        count = min(GUESS_STATES, known.size)
        nearest = np.argsort(np.abs(angles[:, None] - known[None, :]), axis=1, kind="stable")[:, :count]
        nodes = known[nearest]  # (A, count): Lagrange weights of each angle's nearest states
        others = nodes[:, :, None] - nodes[:, None, :]  # x_i - x_j
        np.einsum("aii->ai", others)[...] = 1.0
        factors = (angles[:, None, None] - nodes[:, None, :]) / others
        np.einsum("aii->ai", factors)[...] = 1.0
        weights = np.prod(factors, axis=2)
        guesses = np.einsum("ak,akm->am", weights, shapes[nearest])
        far = np.abs(angles - nodes[:, 0]) > GUESS_DISTANCE
        guesses[far] = np.nan
        return guesses

    def thetas(self, angles: np.ndarray) -> np.ndarray:
        return np.stack([self.found[float(p)][0] for p in angles])

    def deflections(self, angles: np.ndarray) -> np.ndarray:
        return np.array([self.found[float(p)][2] for p in angles])


@dataclass(frozen=True)
class TableLayout:
    """Where a table's angles lie and how they are interpolated (final class): ``interval`` None for
    the pi-periodic table (``size`` equally spaced angles in [0, pi), trigonometric), else Chebyshev on
    [lower, upper] (``size`` + 1 Lobatto points; an aligning trajectory's swept interval). In both the
    angles of size N are every other angle of 2N, bit for bit, so doubling solves only the new ones."""

    interval: tuple[float, float] | None = None

    def angles(self, size: int) -> np.ndarray:
        if self.interval is None:
            return np.arange(size) * math.pi / size
        return chebyshev_points(*self.interval, size)

    def interpolant(self, samples: np.ndarray) -> TrigInterpolant | ChebyshevInterpolant:
        if self.interval is None:
            return trig_interpolant(samples)
        return chebyshev_interpolant(samples, *self.interval)

    def error(self, samples: np.ndarray) -> float:
        """The conservative interpolation error estimate (that of the interpolant of every other sample)."""
        if self.interval is None:
            return interpolation_error(samples)
        return chebyshev_interpolation_error(samples, *self.interval)


@dataclass(frozen=True)
class QuasiStaticTable:
    """Omega*, theta* and n0(-1) on ``angles`` (ascending; :class:`TableLayout`: k pi / N over [0, pi),
    or Chebyshev points of ``layout.interval``), with the interpolation error estimates (absolute) and
    whether they met ``tolerance``."""

    angles: np.ndarray
    omega: np.ndarray
    theta: np.ndarray
    deflection: np.ndarray
    omega_error_estimate: float
    theta_error_estimate: float
    tolerance: float
    converged: bool
    status: str
    wall_time_s: float
    layout: TableLayout = TableLayout()

    @property
    def points(self) -> int:
        return int(self.angles.size)

    @property
    def periodic(self) -> bool:
        return self.layout.interval is None

    def omega_interpolant(self) -> TrigInterpolant | ChebyshevInterpolant:
        return self.layout.interpolant(self.omega)

    def theta_interpolant(self) -> TrigInterpolant | ChebyshevInterpolant:
        return self.layout.interpolant(self.theta)

    def record(self) -> dict:
        """The table's description as flat attributes (HDF5, JSON)."""
        interval = (
            {} if self.periodic else {"table_lower": self.layout.interval[0], "table_upper": self.layout.interval[1]}
        )
        return {
            "quasi_static": "tabulated",
            "table_kind": "periodic" if self.periodic else "interval",
            **interval,
            "table_points": self.points,
            "table_tolerance": self.tolerance,
            "table_error_estimate": self.omega_error_estimate,
            "table_shape_error_estimate": self.theta_error_estimate,
            "table_wall_time_s": self.wall_time_s,
        }


def tabulate(
    problem: CoupledProblem,
    rigidity: float,
    slip_length: float,
    *,
    tolerance: float = DEFAULT_TABLE_TOLERANCE,
    initial_points: int = INITIAL_TABLE_POINTS,
    max_points: int = MAX_TABLE_POINTS,
    progress=None,
) -> QuasiStaticTable:
    """The pi-periodic quasi-static table of ``problem`` at ``rigidity``, refined by doubling from
    ``initial_points`` angles until both interpolation error estimates are at most ``tolerance`` or
    ``max_points`` would be exceeded, or the estimate stops falling as the angles double
    (``converged`` false then, with the estimates and the reason in ``status``).

    Raises :class:`NoQuasiStaticState` when some angle has no quasi-static shape.
    """
    sampler = QuasiStaticSampler(problem, rigidity, slip_length, sample_tolerance(tolerance))
    return refine_table(
        sampler,
        TableLayout(),
        tolerance=tolerance,
        initial_size=initial_points,
        max_points=max_points,
        progress=progress,
    )


def refine_table(
    sampler: QuasiStaticSampler,
    layout: TableLayout,
    *,
    tolerance: float,
    initial_size: int,
    max_points: int = MAX_TABLE_POINTS,
    progress=None,
) -> QuasiStaticTable:
    """The table of ``layout`` from ``sampler``'s states, its size doubled from ``initial_size`` until
    both estimates meet ``tolerance`` (see :func:`tabulate`). The first angles start from the states
    the sampler already knows where it knows some (:meth:`QuasiStaticSampler.interpolated`), each
    new one after from the present table's interpolant."""
    start = time.perf_counter()
    size = initial_size
    angles = layout.angles(size)
    sampler.sample(angles, sampler.interpolated(angles, periodic=layout.interval is None))
    previous, stalls = math.inf, 0
    while True:
        omega, theta = sampler.sample(angles), sampler.thetas(angles)
        omega_error, theta_error = layout.error(omega), layout.error(theta)
        error = max(omega_error, theta_error)
        converged = error <= tolerance
        if progress is not None:
            progress(
                min(1.0, math.log2(size / initial_size + 1) / 6),
                f"table: {angles.size} angles, error {omega_error:.2g}",
            )
        status = (
            f"interpolation error estimates Omega {omega_error:.2g}, theta {theta_error:.2g} exceed "
            f"the tolerance {tolerance:g} with {angles.size} angles"
        )
        # A smooth manifold's estimate falls geometrically once resolved; one that does not fall by
        # half on two doublings in a row, far above the samples' own accuracy, has a jump (a switch
        # between solution branches, or a fold) that more angles cannot resolve.
        stalled = error > STALL_RATIO * previous and error > 100 * sampler.equilibrium_tolerance
        stalls = stalls + 1 if stalled else 0
        if not converged and stalls == 2:
            status += (
                " and do not fall as the angles double (from "
                f"{previous:.2g}): the quasi-static shape is not a smooth function of phi here "
                "(it jumps between solution branches or folds)"
            )
            break
        if converged or 2 * angles.size > max_points:
            status += f" (max_points {max_points})"
            break
        previous = error
        finer = layout.angles(2 * size)
        # start each new shape from the present table's interpolant (off by about its estimate)
        sampler.sample(finer[1::2], layout.interpolant(theta).at(finer[1::2]))
        angles, size = finer, 2 * size
    status = "converged" if converged else status
    return QuasiStaticTable(
        angles,
        omega,
        theta,
        sampler.deflections(angles),
        omega_error,
        theta_error,
        tolerance,
        converged,
        status,
        time.perf_counter() - start,
        layout,
    )


def table_tolerance(scene) -> float:
    """What a scene's quasi-static table is held to: its ``TABLE_SHARE`` of ``numerics.tolerance`` (the
    discretisation gets the rest), else ``DEFAULT_TABLE_TOLERANCE``."""
    tolerance = scene.numerics.tolerance
    return DEFAULT_TABLE_TOLERANCE if tolerance is None else TABLE_SHARE * tolerance


def scene_table(scene, problem: CoupledProblem, progress=None) -> QuasiStaticTable:
    """The quasi-static table of ``scene`` (a :class:`~dynplate.core.scene.Scene`, flexible) on ``problem``,
    to :func:`table_tolerance`. Raises ComputationError where it cannot be made to tolerance."""
    rigidity, tolerance = scene.platelet.rigidity, table_tolerance(scene)
    try:
        table = tabulate(problem, rigidity, problem.platelet.slip_length, tolerance=tolerance, progress=progress)
    except NoQuasiStaticState as error:
        raise ComputationError(
            f"the quasi-static table: {error} (rigidity {rigidity:g}); the manifold must "
            "exist at every orientation (use numerics.quasi_static = 'direct' for a "
            "trajectory)"
        ) from None
    return converged_table(table)


def converged_table(table: QuasiStaticTable) -> QuasiStaticTable:
    """``table``, or ComputationError with its status where it did not reach its tolerance."""
    if not table.converged:
        raise ComputationError(
            f"the quasi-static table: {table.status}; loosen numerics.tolerance (or "
            "use numerics.quasi_static = 'direct' for a trajectory)"
        )
    return table


def tabulated_rhs(
    t: Float[Array, ""], phi: Float[Array, ""], omega: TrigInterpolant | ChebyshevInterpolant
) -> Float[Array, ""]:
    """dphi/dt = Omega*(phi) from the table's interpolant; ``t`` is unused (steady flow)."""
    del t
    return omega(phi)


def tabulated_observation(t: Float[Array, ""], phi: Float[Array, ""], omega: TrigInterpolant):
    """(phi, Omega*(phi), None): the counterpart of :meth:`FlexibleField.observe` for a table (the
    shapes of saved rows come from the theta interpolant)."""
    return phi, tabulated_rhs(t, phi, omega), None

r"""One Coulomb friction boundary part: its terms of step 1 and its local step (34).

On a part ``Gamma_b`` with no penetration and Coulomb friction (20),
regularised by (25), the ALG splits the tangential velocity ``u_T`` from the
slip rate ``delta`` with the multiplier ``sigma_T`` (the tangential stress)
and the augmentation ``r_f``, in 2-D one scalar per P2 node of the part:

* step 1 (31) adds ``int r_f u_T v_T ds`` to the operator and
  ``int (r_f delta + sigma_T) v_T ds`` to the right-hand side;
* step 2 (34): ``delta = -[1 - mu_C [-sigma_n]_+ / |S|]_+ S / (eta_f + r_f)``
  with ``S = sigma_T - r_f u_T`` (:func:`solver.physics.constitutive.slip_multiplier`);
* step 3: ``sigma_T <- sigma_T - r_f (u_T - delta)``.

The normal stress ``sigma_n`` of the threshold is the reaction of the
no-penetration constraint: the residual ``R = A_0 x - b`` of the
unconstrained step-1 equations at the normal velocity dofs of the part,
divided by the lumped boundary mass of each node.  The threshold and the
reaction are a fixed point ``sigma_n = R_n(sigma_n)`` solved along the
iteration (:func:`threshold_normal_stress`: the reaction itself, or a secant
step where the residual ``R_n - sigma_n`` changed sign).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import ufl
from dolfinx import fem
from petsc4py import PETSc

from solver.alg.forms import TransferMatrix
from solver.physics import constitutive as law


class CoulombState(NamedTuple):
    """State of one Coulomb part at its P2 nodes (see :meth:`ViscoplasticProblem.coulomb_state`)."""

    normal_axis: int
    xy: np.ndarray
    sigma_n: np.ndarray
    sigma_T: np.ndarray
    delta: np.ndarray
    u_T: np.ndarray


class FrictionResiduals(NamedTuple):
    """The convergence measures of the Coulomb parts at one iteration (:mod:`solver.alg.residuals`).

    ``change2``, ``norm2``, ``length``: ``int change(sigma_T)^2``, ``int sigma_T^2`` and the parts'
    length (lumped; the paper's increment); ``slip_gap`` = ``max |u_T - delta|`` (m/s).
    """

    change2: float = 0.0
    norm2: float = 0.0
    length: float = 0.0
    slip_gap: float = 0.0

    def combined(self, other):
        """The measures over two sets of parts: sums of the integrals, the larger gap."""
        return FrictionResiduals(self.change2 + other.change2, self.norm2 + other.norm2, self.length + other.length,
                                 max(self.slip_gap, other.slip_gap))


def threshold_normal_stress(sigma_n, reaction_stress, last, omega=1.0):
    r"""One iterate of the fixed point ``sigma_n = R_n(sigma_n)`` of the Coulomb threshold, node by node.

    The threshold ``mu_C [-sigma_n]_+`` feeds back on the reaction ``R_n``: the friction force
    of a node at a thin front tilts the stress of its cell and changes its own ``R_n``.  Under
    a large mu_C the map ``sigma_n -> R_n`` has a slope below -1 there, and the plain iteration
    ``sigma_n <- R_n`` cycles with period two (measured: the front node of the coarse mu_b = 4.8
    collapse at 0.107 s flips between R_n = -6.1 Pa, full friction, and +8.9 Pa, none, for 1 000
    iterations, the equilibrium residual stuck at 37 m/s^2).  Where the residual
    ``F = R_n - sigma_n`` has changed sign since the last iteration the fixed point lies between
    the two iterates, and the node takes the secant step between them,

    .. math::

        \sigma_n \leftarrow \sigma_n - F\,\frac{\sigma_n - \sigma_n^{last}}{F - F^{last}},

    which lands inside the bracket whatever the slope.  Every other node takes
    ``sigma_n + omega F`` (omega = 1 unless a retry relaxes it).

    Args: ``sigma_n`` and ``reaction_stress`` (Pa) per node; ``last`` the memory returned by the
    previous call on these nodes (``None`` at the first); omega in (0, 1].
    Returns ``(next sigma_n, memory for the next call)``.
    """
    residual = reaction_stress - sigma_n
    step = omega * residual
    if last is not None:
        last_sigma, last_residual = last
        bracketed = residual * last_residual < 0
        # where bracketed, F and F_last have opposite signs: F - F_last is nonzero
        slope = np.divide(sigma_n - last_sigma, residual - last_residual,
                          out=np.zeros_like(residual), where=bracketed)
        step = np.where(bracketed, -residual * slope, step)
    return sigma_n + step, (sigma_n, residual)


class SettingsNormalStressRelaxation:
    """omega_n of the fixed point of the Coulomb threshold's normal stress (34), read once per solve
    (:meth:`omega_n`): this one is a problem's ``settings.normal_stress_relaxation`` at that solve.  Any
    object with a method ``omega_n()`` may take its place (the ``normal_stress_relaxation`` argument of
    :class:`~solver.alg.problem.ViscoplasticProblem`): a collapse run passes its recovery policy
    (:class:`solver.collapse.recovery.RecoveryPolicy`: 1 but while a failed step is retried)."""

    def __init__(self, problem):
        self._problem = problem

    def omega_n(self):
        return self._problem.settings.normal_stress_relaxation


class CoulombBoundary:
    """A ``CoulombFriction`` part (serial numbering): its nodes, step-1 terms, multipliers and local step.

    Args:
        tag: the facet tag of the part.
        condition: its :class:`~solver.physics.boundary.CoulombFriction`
            (``condition.mu`` is mu_C of (20), ``condition.eta_f`` the eta_f of (25)).
        facets: its facets.
        normal: ``(axis, sign)`` of its outward normal (axis aligned).
        W, V, V2W: the mixed space, its collapsed P2 velocity space and the
            map of V dofs to W dofs.
        ds: the exterior facet measure with the facet tags.
        r: the (uniform) augmentation parameter of the volume term (Pa s).
        friction_augmentation: the rule of the part's r_f (:mod:`solver.alg.friction_rules`,
            :func:`~solver.alg.friction_rules.friction_augmentation_for`).
        free_facets: the stress-free exterior facets (no condition): where the depth of the material
            above a facet ends (the spectral rule).

    Attributes:
        r_f: the friction augmentation parameter (Pa s/m) at the part's nodes: the rule's uniform
            value, or, for a local rule, the lumped averages of its cell values
            (:meth:`update_augmentation`).
        local_r_f: whether r_f is set cell by cell (the rule's ``local``).
        nodes: P2 node indices of the part in V.
        normal_dofs, tangent_dofs: W dofs of the normal and tangential velocity.
        tangent_v_dofs: V dofs of the tangential velocity.
        lumped_mass: ``int_part phi_i ds`` (m) per node.
        rhs_function: ``r_f delta + sigma_T`` as a V function (the rhs term of (31)).
        sigma_T, delta, sigma_n: multipliers and normal stress per node (Pa, m/s, Pa).
        slip_matrix: the (W x V) matrix of ``int w_t v_t ds`` over the part.
    """

    def __init__(self, tag, condition, facets, normal, W, V, V2W, ds, *, r, friction_augmentation,
                 free_facets=()):
        self._mesh, self._ds = V.mesh, ds
        self.tag, self.condition = tag, condition
        self.normal_axis, self.normal_sign = normal
        tangent = 1 - self.normal_axis
        self.nodes = np.asarray(fem.locate_dofs_topological(V, self._mesh.topology.dim - 1, facets))
        self.normal_dofs = V2W[2 * self.nodes + self.normal_axis]
        self.tangent_dofs = V2W[2 * self.nodes + tangent]
        self.tangent_v_dofs = 2 * self.nodes + tangent
        one = fem.Constant(self._mesh, PETSc.ScalarType(1.0))
        mean_facet_length = fem.assemble_scalar(fem.form(one * ds(tag))) / len(facets)
        self.rule = friction_augmentation
        self.local_r_f = friction_augmentation.local
        if self.local_r_f:
            friction_augmentation.prepare(self._mesh, facets, free_facets)
        self.r_f = np.full(len(self.nodes), float(friction_augmentation.uniform_value(r, mean_facet_length)))
        # a cell-by-cell r_f: a cell field (the coefficient of the step-1 term) and its nodal averages
        self._r_f_field = self._r_f_moments = self._weighted_slip = None
        self.rhs_function = fem.Function(V)
        v, _ = ufl.TestFunctions(W)
        if self.local_r_f:
            self._r_f_field = fem.Function(fem.FunctionSpace(self._mesh, ("DG", 0)))
            self._r_f_moments = fem.form(self._r_f_field * ufl.TestFunction(V)[tangent] * ds(tag))
            # the rhs term int r_f delta v_T ds with the operator's own r_f(x): at u_T = delta the two
            # r_f terms of (31) cancel exactly (with the nodal r_f on the consistent boundary mass they
            # differ by a force proportional to the jumps of r_f between facets, which drove a node-to-node
            # oscillation of u_T at the front and the 16 deg collapse to a crash)
            self._weighted_slip = TransferMatrix(self._r_f_field * ufl.TrialFunction(V)[tangent] * v[tangent] * ds(tag))
            # delta and sigma_T as V functions: the rhs of (31) as a form and as matrix products
            self._delta_function, self._sigma_function = fem.Function(V), fem.Function(V)
        self.weighted_slip_matrix = None
        self.sigma_T, self.delta, self.sigma_n = (np.zeros(len(self.nodes)) for _ in range(3))
        self._delta_change, self._threshold_error = np.zeros(len(self.nodes)), np.zeros(len(self.nodes))
        self._last_normal_iterate = None   # (sigma_n, R_n - sigma_n) of the last iteration
        self.lumped_mass = self.slip_matrix = None   # on the geometry: update_geometry
        self._slip = TransferMatrix(ufl.TrialFunction(V)[tangent] * v[tangent] * ds(tag))
        self._boundary_mass_form = fem.form(ufl.TestFunction(V)[tangent] * ds(tag))

    # ------------------------------------------------------------ step 1
    def step1_terms(self, u, v):
        """The part's terms of (31): ``int r_f u_T v_T ds`` (operator) and ``int (r_f delta + sigma_T) v_T ds`` (rhs)."""
        t, ds = 1 - self.normal_axis, self._ds
        # a uniform r_f stays a Constant: with a cell-function coefficient the assembled operator was
        # measured to differ at round-off between otherwise identical runs of one process
        if not self.local_r_f:
            r_f = fem.Constant(self._mesh, PETSc.ScalarType(self.r_f[0]))
            return r_f * u[t] * v[t] * ds(self.tag), self.rhs_function[t] * v[t] * ds(self.tag)
        return (self._r_f_field * u[t] * v[t] * ds(self.tag),
                (self._r_f_field * self._delta_function[t] + self._sigma_function[t]) * v[t] * ds(self.tag))

    def update_augmentation(self, cell_r, cell_heights, density, dt):
        r"""r_f (Pa s/m) cell by cell on each facet, and at the nodes the lumped average
        ``int r_f phi_i ds / int phi_i ds``.  Call before the operator is assembled; a no-op for a
        uniform r_f.

        The cell values are the rule's (:mod:`solver.alg.friction_rules`): ``r_c / h_c`` with the
        local augmentation (``r_c`` the cell's r, ``h_c`` its smallest altitude: the boundary term
        weighs like the volume term next to it, as the uniform ``r / h_b``), or the spectral values
        on the cells of the part's facets.
        """
        if not self.local_r_f:
            return
        values = self.rule.cell_values(cell_r, cell_heights, density, dt)
        self._r_f_field.x.array[self._r_f_field.function_space.dofmap.list.array] = values
        moments = fem.assemble_vector(self._r_f_moments).array[self.tangent_v_dofs]
        self.r_f = moments / self.lumped_mass
        self.weighted_slip_matrix = self._weighted_slip.assemble()
        self.set_multipliers(self.sigma_T, self.delta)

    def update_geometry(self):
        """Re-assemble the lumped boundary mass and the slip matrix on the current node positions."""
        m = fem.assemble_vector(self._boundary_mass_form).array
        self.lumped_mass = m[self.tangent_v_dofs].copy()
        self.slip_matrix = self._slip.assemble()

    def add_slip_rhs(self, b):
        """``b += int (r_f delta + sigma_T) v_T ds`` (the rhs term of (31), as matrix products)."""
        if self.weighted_slip_matrix is None:
            b += self.slip_matrix @ self.rhs_function.x.array
        else:
            b += self.weighted_slip_matrix @ self._delta_function.x.array + self.slip_matrix @ self._sigma_function.x.array

    # ------------------------------------------------------- steps 2-3
    def local_step(self, reaction, x, normal_stress_relaxation, relax):
        """(34) and the sigma_T update from the step-1 solution ``x`` and its reaction ``R = A_0 x - b``
        at the part's normal dofs (``reaction``, in the order of ``normal_dofs``).

        ``relax``: sigma_n is the next iterate of its fixed point (:func:`threshold_normal_stress`
        with ``normal_stress_relaxation``); else (the first iteration on a mesh) the reaction itself.
        Returns the part's :class:`FrictionResiduals`.
        """
        # sigma_n: the reaction of u.n = 0 per unit length of boundary (outward sign)
        normal_stress = self.normal_sign * reaction / self.lumped_mass
        self.sigma_n = self._threshold_normal_stress(normal_stress, normal_stress_relaxation, relax)
        u_T = x[self.tangent_dofs]
        # (34): the proximal map of the regularised friction (25) at S = sigma_T - r_f u_T
        mu, eta_f = self.condition.mu, self.condition.eta_f
        delta = law.slip_multiplier(self.sigma_T - self.r_f * u_T, self.sigma_n, mu, eta_f, self.r_f)
        # step 3: sigma_T <- sigma_T - r_f (u_T - delta)
        gap = u_T - delta
        change = -self.r_f * gap
        # the terms of the residuals (:meth:`slip_residual_force`, :meth:`threshold_residual_force`)
        self._delta_change = delta - self.delta
        self._threshold_error = mu * np.abs(normal_stress - self.sigma_n)
        self.set_multipliers(self.sigma_T + change, delta)
        return FrictionResiduals(self.lumped_mass @ change ** 2, self.lumped_mass @ self.sigma_T ** 2,
                                 self.lumped_mass.sum(), np.abs(gap).max(initial=0.0))

    def begin_solve(self):
        """Start the threshold's fixed point afresh: its secant brackets iterates of one solve only
        (a step's first iterate is no bracket of the last one's, and a run resumed from its
        checkpoint starts the step as the uninterrupted run)."""
        self._last_normal_iterate = None

    def _threshold_normal_stress(self, reaction_stress, omega, relax):
        """The next sigma_n of the threshold (:func:`threshold_normal_stress`); the first iteration on
        a mesh (``relax`` false) takes the reaction itself."""
        if not relax:
            self._last_normal_iterate = None
            return reaction_stress.copy()
        sigma_n, self._last_normal_iterate = threshold_normal_stress(
            self.sigma_n, reaction_stress, self._last_normal_iterate, omega)
        return sigma_n

    def slip_residual_force(self, size):
        """The part's dual residual (N/m, a W vector) from V arrays of ``size``: ``int r_f (delta^n -
        delta^{n-1}) v_T ds`` (with the operator's r_f(x) when r_f is set cell by cell), a term of the
        equilibrium residual of :mod:`solver.alg.residuals`."""
        dual = np.zeros(size)
        if self.weighted_slip_matrix is None:
            dual[self.tangent_v_dofs] = self.r_f * self._delta_change
            return self.slip_matrix @ dual
        dual[self.tangent_v_dofs] = self._delta_change
        return self.weighted_slip_matrix @ dual

    def threshold_residual_force(self, size):
        """The part's threshold error (N/m, a W vector) from V arrays of ``size``: ``int mu_C |R_n -
        sigma_n| v_T ds`` of a relaxed normal stress (:mod:`solver.alg.residuals`)."""
        threshold = np.zeros(size)
        threshold[self.tangent_v_dofs] = self._threshold_error
        return self.slip_matrix @ threshold

    def set_multipliers(self, sigma_T, delta):
        """Set sigma_T (Pa) and delta (m/s) at the nodes, and the rhs function ``r_f delta + sigma_T``."""
        self.sigma_T, self.delta = sigma_T, delta
        self.rhs_function.x.array[self.tangent_v_dofs] = self.r_f * self.delta + self.sigma_T
        if self.local_r_f:
            self._delta_function.x.array[self.tangent_v_dofs] = delta
            self._sigma_function.x.array[self.tangent_v_dofs] = sigma_T

    # ------------------------------------------- the multiplier vector
    def multiplier_pieces(self):
        """The part's slices of the multiplier vector: ``sigma_T, r_f delta``."""
        return [self.sigma_T, self.r_f * self.delta]

    def multiplier_weights(self):
        """Weights of the two slices: ``sqrt`` of the lumped mass (an L2 norm in Pa m)."""
        w = np.sqrt(self.lumped_mass)
        return [w, w]

    def read_multipliers(self, z, offset):
        """Set the multipliers from the slices of ``z`` at ``offset``; return the offset after them."""
        m = len(self.sigma_T)
        self.set_multipliers(z[offset:offset + m].copy(), z[offset + m:offset + 2 * m] / self.r_f)
        return offset + 2 * m

    # ------------------------------------------------------------ state
    def saved(self):
        """Copies of ``(sigma_T, delta, sigma_n)``, for :meth:`restore`."""
        return self.sigma_T.copy(), self.delta.copy(), self.sigma_n.copy()

    def restore(self, saved):
        sigma_T, delta, sigma_n = saved
        self.set_state(sigma_T, delta)
        self.sigma_n = sigma_n.copy()

    def set_state(self, sigma_T, delta):
        """Set sigma_T and delta from any array-likes of one value per node."""
        n = len(self.nodes)
        self.set_multipliers(np.array(sigma_T, dtype=float).reshape(n), np.array(delta, dtype=float).reshape(n))

    def nodal_state(self, xy, u):
        """:class:`CoulombState` from the V dof coordinates ``xy`` and the V dof values ``u`` of the velocity."""
        return CoulombState(self.normal_axis, xy[self.nodes], self.sigma_n.copy(), self.sigma_T.copy(),
                            self.delta.copy(), u[self.tangent_v_dofs].copy())

    def destroy(self):
        self._slip.destroy()
        if self._weighted_slip is not None:
            self._weighted_slip.destroy()

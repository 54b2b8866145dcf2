r"""The Newton step solver (``step_solver = "newton"``): a semismooth Newton augmented Lagrangian method.

It solves the same discrete step problem as the ALG (:mod:`solver.alg.problem`,
with ``multiplier_points = "gauss"``): momentum (31) with the stress deviator
``sigma'`` held at the points of the degree-2 rule, the flowing law (7) with
the Drucker–Prager yield limit (9) and a constant or mu(I) viscosity (14) at
every point, and the regularised Coulomb law (25) with the threshold
``mu_C [-sigma_n]_+`` at every node of a Coulomb part, ``sigma_n`` the
reaction of no penetration.  The method is the augmented Lagrangian (proximal
point) iteration on the multipliers ``(sigma', sigma_T)`` whose every
sub-problem is solved by a semismooth Newton method (SSNAL; Li, Sun & Toh,
SIAM J. Optim. 28, 2018, for the scheme):

1. *Inner problem* at fixed multipliers ``(sigma'_k, sigma_T,k)`` and
   ``r = beta c`` (``c`` the ALG's local augmentation, :mod:`solver.alg.augmentation`,
   ``r_f = beta c_f`` on the Coulomb parts): find ``(u, p, s)`` with

   .. math::

       K_0 x - b + \sum_q w_q D_q(v)^T \sigma'(T_q, p_q) - \sum M_b\,\sigma_T(S, s) = 0,
       \qquad m s = \mathrm{sgn}\,R_n(x, s),

   ``T_q = sigma'_k + r D_q(u)`` and ``S = sigma_T,k - r_f u_T``, the stresses
   given by the proximal maps of :mod:`solver.physics.proximal`.  These are
   semismooth equations; Newton's method with the generalised Jacobian
   (:mod:`solver.alg.newton_system`: the tangent of the proximal map, its
   derivative in ``p`` through ``kappa(p)`` and the mu(I) viscosity, the
   threshold's in ``s``) converges quadratically once the rigid and plastic
   points and the stick and slip nodes are identified (measured: residuals
   38 -> 2.1 -> 5.2e-2 -> 2.6e-4 -> 8e-7 m/s^2 on a collapse step).
2. *Outer step*: the multipliers become the inner solution's stresses,
   ``sigma'_k <- sigma'(T, p)`` and ``sigma_T,k <- sigma_T(S, s)``.  At a
   fixed point ``D(u) = gamma`` and ``u_T = delta``: the solution of the
   step, whatever ``beta`` (so the solution does not depend on it, and a
   resting mass stays exactly at rest).

Why an outer loop: where the material is rigid its stress is not determined
by the velocity, only bounded by the yield limit; a Newton step on the
unregularised equations is singular there, and regularising it by a minimum
change of the stress (a primal-dual active set method) breaks admissibility
at the many points near yield and diverged in every test, even from states
converged to 1e-6.  The proximal term keeps every inner problem regular and
every stress admissible.  The outer iteration converges linearly, at a rate
that improves with ``beta``; a large ``beta`` makes the inner problem's kinks
sharper (its Newton steps cycle from beta = 300 on in the collapse), so beta
adapts: each solve starts at :data:`BETA_START`, grows by
:data:`BETA_FACTOR` after an inner solve of at most three Newton steps, up to
:data:`BETA_MAX`, and an inner solve that fails (no convergence in
:data:`INNER_ITERATIONS` steps, or its residual growing) is redone from the
last accepted state with beta divided by :data:`BETA_FACTOR`, down to
:data:`BETA_MIN`.  Beta changes the iteration's path only: the residual rule
below decides convergence.

Convergence (the residual rule of :mod:`solver.alg.residuals`): the largest
unbalanced force per unit mass of momentum and of the threshold's equation
below ``residual_tol g``, the compatibility gaps ``h ||D(u) - gamma||`` and ``|u_T -
delta|`` below ``residual_tol U`` and, in a time step, below ``residual_tol g dt``
(:attr:`NewtonStepSolver.gap_bound`); the yield limit is evaluated at the
iterate's own pressure (its residual is zero).  The
inner solves stop at :data:`INNER_FRACTION` of the force bound.
"""
from __future__ import annotations

import time

import numpy as np
import ufl
from dolfinx import fem
from dolfinx.fem import petsc as fem_petsc

from solver.alg.newton_system import NewtonMatrix, PointOperators
from solver.alg.residuals import INCREMENTS, OPTIMALITY_RESIDUALS
from solver.alg.settings import SolveResult
from solver.errors import ConvergenceError, FactorisationError
from solver.physics import proximal

#: beta at the start of each solve, its growth and its bounds (r = beta c of the ALG's local augmentation c).
BETA_START, BETA_FACTOR, BETA_MAX, BETA_MIN = 10.0, 3.0, 1000.0, 1.0
#: Newton steps of one inner solve before it counts as failed; beta grows after one of at most FAST_INNER.
INNER_ITERATIONS, FAST_INNER = 8, 3
#: The inner solves' bound on the forces, as a fraction of the step's; the growth of its residual that fails it.
INNER_FRACTION = 0.1
#: Halvings of a Newton step at most; the relative residual of the Krylov solve of a Newton direction.
BACKTRACKS, KRYLOV_RTOL = 4, 1e-4
#: A full Newton step that reduces the residual below this fraction lets the next one reuse its LU.
REUSE_BELOW = 0.1



class NewtonStepSolver:
    """The Newton step solver of one :class:`~solver.alg.problem.ViscoplasticProblem` (one mesh).

    The problem calls :meth:`update_geometry` after every change of the node positions, dt or the
    Dirichlet parts, and :meth:`solve` for a step; the state (``u``, ``p``, ``sigma'``, ``gamma``,
    ``sigma_T``, ``delta``, ``sigma_n``) is read from and written to the problem, so either solver can
    continue from the other's state.
    """

    def __init__(self, problem):
        self.problem = problem
        self.points = PointOperators(problem)
        (u, p), (v, q) = ufl.TrialFunctions(problem.W), ufl.TestFunctions(problem.W)
        mass_rate = problem.forms.mass_rate
        self._physical_form = fem.form((mass_rate * ufl.inner(u, v) - p * ufl.div(v) - q * ufl.div(u)) * ufl.dx)
        #: counts and wall times (s) of the Newton matrices' factorisations and back-substitutions
        self.linear_algebra = dict(factorisations=0, factorisation_seconds=0.0,
                                   back_substitutions=0, back_substitution_seconds=0.0)
        self.matrix = NewtonMatrix(problem, self.points, self._physical_form, self.linear_algebra)
        self._dirichlet = None

    # ----------------------------------------------------------------- set-up
    def update_geometry(self):
        """The element blocks, K_0 and the Dirichlet data on the current mesh, dt and parts (a new pattern if
        the parts have come to fix the pressure's constant, or ceased to)."""
        self.points.update_geometry()
        if (self.matrix.mean_row is None) != self.problem.pressure_is_determined:
            self.matrix.destroy()
            self.matrix = NewtonMatrix(self.problem, self.points, self._physical_form, self.linear_algebra)
        self.matrix.update_geometry()
        bcs = self.problem.constraints.bcs
        dofs = np.unique(np.concatenate([bc.dof_indices()[0] for bc in bcs])) if bcs else np.zeros(0, np.int32)
        values = self.problem.operator.b.duplicate()
        values.set(0.0)
        fem_petsc.set_bc(values, bcs)
        self._dirichlet = (dofs.astype(np.int64), values.array[dofs].copy())
        values.destroy()
        self.matrix.set_constraints(dofs)

    def prepare(self):
        """The step solver's operators on the current geometry, dt and parts (the problem's hook)."""
        self.update_geometry()

    def boundary_velocity_changed(self):
        """A Velocity part's data changed: the Dirichlet data again."""
        self.update_geometry()

    def destroy(self):
        self.matrix.destroy()

    @property
    def gap_bound(self):
        """The bound (m/s) of the compatibility gaps: the ALG's ``residual_tol U``, or, in a time step, the velocity
        ``residual_tol g dt`` that an unbalanced force at the force bound leaves over the step, if smaller.

        The inner solves balance the forces exactly, so the gaps alone carry a step's error; ``residual_tol U`` is
        100-300 times ``residual_tol g dt`` at the collapse's steps and let a stuck front creep at it (measured: a
        film that stops at 0.166 s with the ALG stopped at 0.170 s whatever residual_tol, and a coarse collapse's
        front 1.4 mm off at residual_tol 1e-3)."""
        pb = self.problem
        if pb.dt is None:
            return pb.velocity_tolerance
        return min(pb.velocity_tolerance, pb.acceleration_tolerance * pb.dt)

    # ------------------------------------------------------------ equations
    def _evaluate(self, x, s, sigma_k, sigma_T_k, r, r_f):
        """The stresses, residuals and measures at ``(x, s)`` for the multipliers and ``r``, ``r_f``."""
        pb, pts = self.problem, self.points
        D, p = pts.strain_rate(x), pts.pressure(x)
        local = proximal.dissipation_proximal(sigma_k + r[:, None] * D, p, pb.rheology, r)
        F = self.matrix.k0 @ x - self._b + pts.force(local.stress, len(x))
        friction = []
        for part, sT, rf, offset in zip(pb.coulomb_parts, sigma_T_k, r_f, self.matrix.normal_offsets[:-1]):
            u_T = x[part.tangent_dofs]
            sn = s[offset:offset + len(u_T)]
            law = proximal.friction_proximal(sT - rf * u_T, sn, part.condition.mu, part.condition.eta_f, rf)
            force = np.zeros(2 * pb.V.dofmap.index_map.size_local)
            force[part.tangent_v_dofs] = law.stress
            F -= part.slip_matrix @ force
            friction.append((law, u_T, sn))
        F_s = np.concatenate([sn * part.lumped_mass - part.normal_sign * F[part.normal_dofs]
                              for part, (_, _, sn) in zip(pb.coulomb_parts, friction)]) if friction else np.zeros(0)
        return dict(D=D, p=p, local=local, F=F, F_s=F_s, friction=friction)

    def _measures(self, ev):
        """The optimality residuals of :mod:`solver.alg.residuals` at an evaluation (m/s^2; gaps in m/s)."""
        pb = self.problem
        F = ev["F"]
        unbalanced = np.abs(F[self._free_dofs]) / self._free_mass
        equilibrium = unbalanced.max(initial=0.0)
        merit = float(unbalanced @ unbalanced)
        threshold = 0.0
        if pb.coulomb_parts:
            size = 2 * pb.V.dofmap.index_map.size_local
            total = np.zeros(len(F))
            for part, offset in zip(pb.coulomb_parts, self.matrix.normal_offsets[:-1]):
                error = np.zeros(size)
                m = len(part.normal_dofs)
                error[part.tangent_v_dofs] = part.condition.mu * np.abs(ev["F_s"][offset:offset + m]) / part.lumped_mass
                total += part.slip_matrix @ error
            threshold_force = np.abs(total[self._free_dofs]) / self._free_mass
            threshold = threshold_force.max(initial=0.0)
            merit += float(threshold_force @ threshold_force)
        ev["merit"] = np.sqrt(merit)
        gap = np.hypot(*(ev["D"] - ev["local"].strain_rate).T) * pb.dg1.node_heights
        slip_gap = max((np.abs(u_T - law.slip_rate).max(initial=0.0) for law, u_T, _ in ev["friction"]), default=0.0)
        ev["measures"] = dict(equilibrium=equilibrium, yield_limit=0.0, friction_threshold=threshold,
                              strain_rate_gap=gap.max(initial=0.0), slip_gap=slip_gap)
        return ev["measures"]

    def _newton_step(self, ev, x, s, r, r_f, reuse=False):
        """The Newton direction ``(dx, ds)`` of the inner problem at its evaluation ``ev``."""
        pb = self.problem
        self._assemble(ev, r, r_f)
        rhs = np.zeros(self.matrix.size)
        N = self.matrix.num_w
        rhs[:N] = -ev["F"]
        rhs[self._dirichlet[0]] = 0.0
        rhs[N:N + len(s)] = -ev["F_s"]
        if self.matrix.mean_row is not None:
            rhs[self.matrix.mean_row] = -self.matrix.pressure_mass @ x[pb._P2W]
        step = self.matrix.solve(rhs, KRYLOV_RTOL, reuse)
        return step[:N], step[N:N + len(s)]

    def _assemble(self, ev, r, r_f):
        """The Newton matrix at an evaluation: the proximal maps' tangents (times r, since T = sigma'_k + r D)
        and pressure derivatives, the friction's derivatives in u_T (times -r_f) and in s."""
        local = ev["local"]
        vv, vp = self.points.tangent_blocks(local.tangent * r[:, None, None], local.pressure_derivative)
        self.matrix.assemble(vv, vp, [(law.shear_derivative * (-rf), law.normal_derivative)
                                      for (law, _, _), rf in zip(ev["friction"], r_f)])

    # ------------------------------------------------------------------ solve
    def solve(self):
        """Solve the step from the problem's state; a :class:`SolveResult` whose ``iterations`` are the Newton
        steps and ``outer_iterations`` the multiplier updates (``settings.max_iterations`` bounds both);
        ``inner_lengths`` gives the number of entries of the residual histories that each inner solve made."""
        pb, settings, t0 = self.problem, self.problem.settings, time.perf_counter()
        x, s, sigma, sigma_T = self._start()
        force_bound, gap_bound = pb.acceleration_tolerance, self.gap_bound
        c, c_f = pb.augmentation.nodes, [part.r_f for part in pb.coulomb_parts]
        self._history = {name: [] for name in OPTIMALITY_RESIDUALS + INCREMENTS}
        self._inner_lengths, self._elapsed, self._solves, self._t0 = [], [], [], t0
        counts = self.linear_algebra
        self._solves0 = counts["factorisations"] + counts["back_substitutions"]
        accepted, beta = (x, s, sigma, sigma_T), BETA_START
        self._steps, reductions, outer, converged = 0, 0, 0, False
        while self._steps < settings.max_iterations and outer + reductions < settings.max_iterations:
            x, s, sigma, sigma_T = accepted
            outcome = self._inner_solve(x, s, sigma, sigma_T, beta * c, [beta * cf for cf in c_f], force_bound)
            if outcome is None:
                reductions += 1
                beta /= BETA_FACTOR
                if beta < BETA_MIN:
                    break
                continue
            x, s, ev, measures, inner = outcome
            outer += 1
            if measures["strain_rate_gap"] <= gap_bound and measures["slip_gap"] <= gap_bound and max(
                    measures["equilibrium"], measures["friction_threshold"]) <= force_bound:
                converged = True
                self._write_state(x, s, ev)
                break
            accepted = (x, s, ev["local"].stress.copy(), [law.stress.copy() for law, _, _ in ev["friction"]])
            if inner <= FAST_INNER:
                beta = min(beta * BETA_FACTOR, BETA_MAX)
        result = SolveResult(converged, self._steps, {k: np.asarray(v) for k, v in self._history.items()},
                             time.perf_counter() - t0, reductions, force_bound, "residuals")
        result.outer_iterations = outer
        result.inner_lengths = self._inner_lengths
        result.elapsed, result.linear_solves = np.asarray(self._elapsed), np.asarray(self._solves)
        if not converged and settings.raise_on_failure:
            raise ConvergenceError(
                f"Newton step solver did not converge in {result.iterations} Newton steps and "
                f"{result.outer_iterations} multiplier updates ({pb.tolerance_description()}, "
                f"{gap_bound:.3g} m/s); final residuals "
                + ", ".join(f"{k} = {v:.3g}" for k, v in result.final_residuals.items()
                            if k in ("equilibrium", "friction_threshold", "strain_rate_gap", "slip_gap")), result)
        return result

    def _start(self):
        """The fixed right-hand side, the free dofs, and the state ``(x, s, sigma', sigma_T)`` a solve starts from."""
        pb = self.problem
        pb.forms.assemble_fixed_rhs()
        self._b = pb.forms.b_fixed.array.copy()
        self._free_dofs, self._free_mass = pb._free_velocity_mass()
        dofs, values = self._dirichlet
        x = pb.x.array.copy()
        x[dofs] = values
        sigma = proximal.deviator_coordinates(pb.dg1.point_values(pb.sigma_dev.x.array.reshape(-1, 3)))
        sigma_T = [part.sigma_T.copy() for part in pb.coulomb_parts]
        s = np.concatenate([part.sigma_n for part in pb.coulomb_parts]) if pb.coulomb_parts else np.zeros(0)
        return x, s, sigma, sigma_T

    def linearisation(self, x, s, beta=BETA_START):
        """For checks: the inner residual ``(F_x, F_s)`` (Dirichlet rows zero) at ``(x, s)`` with the problem's
        multipliers and ``r = beta c``, and the Newton matrix there (PETSc; the Dirichlet rows and columns
        the identity, the zero-mean row if any)."""
        _, _, sigma, sigma_T = self._start()
        r, r_f = beta * self.problem.augmentation.nodes, [beta * part.r_f for part in self.problem.coulomb_parts]
        ev = self._evaluate(x, s, sigma, sigma_T, r, r_f)
        self._assemble(ev, r, r_f)
        F = ev["F"].copy()
        F[self._dirichlet[0]] = 0.0
        return np.concatenate([F, ev["F_s"]]), self.matrix.A

    def _inner_solve(self, x, s, sigma, sigma_T, r, r_f, force_bound):
        """Newton's method on the inner problem from ``(x, s)``; ``(x, s, evaluation, measures, steps)``, or
        ``None`` if it failed: not below the inner bound in :data:`INNER_ITERATIONS` steps, or its residual not
        finite.  Below the step's own bound, a full step that does not halve the residual ends it too (the
        residual is at its round-off: the inner bound can be below it at tight tolerances).  Each step backtracks (halving, :data:`BACKTRACKS` times at most) until the L2 norm of the
        unbalanced forces per unit mass decreases; if no length decreases it, the best one is taken (the
        active sets can need a step that raises it)."""
        ev = self._evaluate(x, s, sigma, sigma_T, r, r_f)
        measures = self._record(ev)
        self._inner_lengths.append(1)
        reuse, stagnated = False, False
        for inner in range(INNER_ITERATIONS + 1):
            forces = max(measures["equilibrium"], measures["friction_threshold"])
            if forces <= INNER_FRACTION * force_bound or (stagnated and forces <= force_bound):
                return x, s, ev, measures, inner
            if not np.isfinite(ev["merit"]) or inner == INNER_ITERATIONS \
                    or self._steps >= self.problem.settings.max_iterations:
                return None
            try:
                dx, ds = self._newton_step(ev, x, s, r, r_f, reuse)
            except FactorisationError:
                return None
            before = ev["merit"]
            self._steps += 1
            best = None
            for k in range(BACKTRACKS + 1):
                length = 0.5 ** k
                trial = self._evaluate(x + length * dx, s + length * ds, sigma, sigma_T, r, r_f)
                self._measures(trial)
                if best is None or trial["merit"] < best[1]["merit"]:
                    best = (length, trial)
                if trial["merit"] < (1.0 - 1e-4 * length) * ev["merit"]:
                    break
            length, ev = best
            x, s = x + length * dx, s + length * ds
            measures = self._record(ev)
            self._inner_lengths[-1] += 1
            # in the fast phase the matrix changes little: its last LU preconditions the next direction
            reuse = length == 1.0 and ev["merit"] < REUSE_BELOW * before
            # a full step that no longer halves the residual: it is at round-off (below the bound, accepted)
            stagnated = length == 1.0 and ev["merit"] > 0.5 * before
        return None

    def _record(self, ev):
        """The measures of an evaluation (those the line search took, if it did), appended to the history."""
        measures = ev.get("measures") or self._measures(ev)
        for name in OPTIMALITY_RESIDUALS:
            self._history[name].append(measures[name])
        for name in INCREMENTS:
            self._history[name].append(float("nan"))
        counts = self.linear_algebra
        self._elapsed.append(time.perf_counter() - self._t0)
        self._solves.append(counts["factorisations"] + counts["back_substitutions"] - self._solves0)
        return measures

    def _write_state(self, x, s, ev):
        """The solution into the problem: u, p, sigma', gamma at the DG1 dofs, the Coulomb multipliers."""
        pb, local = self.problem, ev["local"]
        pb.x.array[:] = x
        pb.w.x.array[:] = x
        pb.u.x.array[:] = x[pb._V2W]
        pb.p.x.array[:] = x[pb._P2W]
        pb.sigma_dev.x.array[:] = pb.dg1.vertex_values(proximal.deviator_components(local.stress)).ravel()
        pb.gamma.x.array[:] = pb.dg1.vertex_values(proximal.deviator_components(local.strain_rate)).ravel()
        pb._D_nodes.x.array[:] = pb.dg1.strain_rate(x)
        pb._p_nodes.x.array[:] = pb.dg1.pressure(pb.p.x.array)
        pb._p_relaxed = pb._p_nodes.x.array.copy()
        eta, _ = pb.rheology.local_law(local.norm, ev["p"])
        pb.viscosity_nodes.x.array[:] = np.maximum(eta, pb.rheology.floor_of_augmentation)
        for part, (law, _, sn) in zip(pb.coulomb_parts, ev["friction"]):
            part.set_multipliers(law.stress.copy(), law.slip_rate.copy())
            part.sigma_n = sn.copy()

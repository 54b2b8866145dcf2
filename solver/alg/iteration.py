r"""The decomposition-coordination / augmented Lagrangian iteration (ALG), Appendix 7.

One nonlinear problem -- steady (no inertia) or one backward-Euler step
(26)-(30) -- on a fixed DOLFINx mesh, solved by the three steps of
Appendix 7.2 at every iteration ``n``:

Step 1, eqs. (31)-(32): a linear Stokes-type problem for ``(u, p)``

.. math::

    \int \rho\frac{u - u^{k-1}}{\Delta t}\cdot v + r D(u):D(v) - p\,\mathrm{div}\,v
        - q\,\mathrm{div}\,u \,dx + \sum_{\Gamma_b} \int r_f u_T v_T \,ds
    = \int \rho f\cdot v - (\sigma' - r\gamma):D(v)\,dx
        + \sum_{\Gamma_b} \int (r_f\delta + \sigma_T) v_T\,ds + \int t\cdot v\,ds_N

Step 2, eqs. (33)-(34): node-wise proximal maps for the strain-rate multiplier
``gamma`` (DG1 nodes) and the slip multiplier ``delta`` (P2 boundary nodes),
with ``eta(||D(u)||, p)`` and ``kappa(p)`` updated from the step-1 fields.

Step 3: multiplier updates ``sigma' += r (D(u) - gamma)`` and
``sigma_T -= r_f (u_T - delta)``.

The material-derivative term ``u . grad u`` of (26) is absent: the time
stepper moves the mesh with the material (Lagrangian/ALE frame), so the
step-1 operator depends only on the mesh, ``dt``, ``r`` and ``r_f`` and is
assembled and factorised (MUMPS LDL^T, or LU: ``settings.factorisation``) once, then reused by every iteration;
only the right-hand side is re-assembled.

Spaces (Appendix 7.2): velocity continuous P2, pressure continuous P1,
``sigma'`` and ``gamma`` discontinuous P1 stored as ``(xx, yy, xy)``,
``sigma_T`` and ``delta`` on the P2 nodes of each Coulomb boundary part
(one tangential component per node in 2-D).

The normal stress ``sigma_n`` of the friction law is the reaction of the
no-penetration constraint: the residual of the unconstrained step-1
equations at the constrained normal velocity dofs, divided by the lumped
boundary mass of each node.  At convergence it is the normal component of
``sigma n`` in the sense of the weak form (on a resting column it equals
minus the weight of the column above the node per unit area).

:class:`AugmentedLagrangianIteration` runs it on a
:class:`~solver.alg.problem.ViscoplasticProblem`, which holds the state; the
problem's collaborators each own one role:

- :class:`~solver.alg.constraints.DirichletConstraints`: the Dirichlet parts of step 1;
- :class:`~solver.alg.coulomb.CoulombBoundary`: one Coulomb part, its terms of (31) and its step (34);
- :class:`~solver.alg.forms.Step1Forms`: the forms of (31)-(32), compiled once;
- :class:`~solver.alg.forms.DG1Projection`: ``D(u)`` and ``p`` at the DG1 nodes, and their quadrature;
- :class:`~solver.alg.operator.Step1Operator`: the matrices, the factorisation, the back-substitutions;
- :class:`~solver.alg.multipliers.MultiplierVector`: the multipliers as one vector (the accelerator's variable).
"""
from __future__ import annotations

import time
from types import MappingProxyType

import numpy as np
import ufl
from dolfinx import fem

from solver.alg.acceleration import accelerator_for
from solver.alg.coulomb import FrictionResiduals
from solver.alg.residuals import ConvergenceMonitor
from solver.alg.settings import SolveResult
from solver.errors import ConvergenceError, require
from solver.physics import constitutive as law


class AugmentedLagrangianIteration:
    """The ALG (``step_solver = "alg"``) of one :class:`~solver.alg.problem.ViscoplasticProblem`: steps 1-3 of
    Appendix 7.2 until the stopping rule of :mod:`solver.alg.residuals` holds, on the problem's state and
    its factorised step-1 operator."""

    #: the ALG factorises through the problem's step-1 operator, whose counts the problem adds itself
    linear_algebra = MappingProxyType({})

    def __init__(self, problem):
        self.problem = problem

    def prepare(self):
        """The step-1 operator assembled and factorised on the current geometry, dt and parts (the problem's hook)."""
        self.problem.operator.assemble_and_factorise()

    def boundary_velocity_changed(self):
        """A Velocity part's data changed: the lifting of the step-1 right-hand side again."""
        self.problem.operator.assemble_lifting()

    def destroy(self):
        """Nothing of its own to free (the operator is the problem's)."""

    def solve(self):
        """Run the iteration from the problem's current state; return a :class:`SolveResult`.

        Raises :class:`ConvergenceError` (with the result attached) when the
        tolerance is not met within ``max_iterations`` and
        ``settings.raise_on_failure`` is true.
        """
        pb = self.problem
        s, t0 = pb.settings, time.perf_counter()
        # during the solve sigma' and gamma are held at the points of the local step (DG1Projection)
        pb._multipliers_at_points(True)
        sigma = pb.sigma_dev.x.array.reshape(-1, 3)
        gamma = pb.gamma.x.array.reshape(-1, 3)
        monitor = ConvergenceMonitor(s, pb.dg1, pb.coulomb_parts, pb._free_velocity_mass(), pb.augmentation,
                                     pb.rheology.mu_s, pb.acceleration_tolerance, pb.velocity_tolerance,
                                     (pb.velocity_scale, pb.strain_rate_scale, pb.stress_scale))
        converged, n, r = False, 0, pb.augmentation.nodes
        pb.forms.assemble_fixed_rhs()
        mixing = accelerator_for(s)
        # omega_n of the Coulomb threshold, once per solve (its owner may change it between solves)
        omega_n = pb.normal_stress_relaxation.omega_n()
        require(isinstance(omega_n, (int, float)) and 0 < omega_n <= 1, "normal_stress_relaxation.omega_n()",
                omega_n, "must be a number in (0, 1]")
        for part in pb.coulomb_parts:
            part.begin_solve()
        for n in range(1, s.max_iterations + 1):
            u_prev = pb.u.x.array.copy()
            z = pb.multipliers.vector(pb._p_relaxed) if mixing is not None and pb.has_iterated else None
            self.stokes_step()
            D = pb._D_nodes.x.array.reshape(-1, 3)
            # the relaxations start from the second iteration on this mesh
            relax = pb.has_iterated
            if not relax:
                pb._p_relaxed = pb._p_nodes.x.array.copy()
            else:
                pb._p_relaxed += s.pressure_relaxation * (pb._p_nodes.x.array - pb._p_relaxed)
            p = pb._p_relaxed
            # step 2 (33) at the DG1 nodes, with eta and kappa at (||D(u)||, p_bar); step 3 for sigma'
            eta, kappa = pb.rheology.local_law(law.tensor_norm(D), p)
            gamma_new = law.strain_rate_multiplier(sigma + r[:, None] * D, eta, kappa, r)
            gamma_change = gamma_new - gamma
            sigma += r[:, None] * (D - gamma_new)
            gamma[:] = gamma_new
            # step 2 (34) and step 3 on the Coulomb parts
            friction = self.friction_step(relax, omega_n)
            if z is not None:
                pb.multipliers.set(mixing.update(z, pb.multipliers.vector(pb._p_relaxed)), pb._p_relaxed)
            if monitor.record(D=D, gamma=gamma, gamma_change=gamma_change, sigma=sigma, eta=eta, p=pb._p_nodes.x.array,
                              p_bar=p, friction=friction, u=pb.u.x.array, u_prev=u_prev, last=n == s.max_iterations):
                converged = True
                break
        if n:
            # the local r (and the output) never below the floor (a total floor leaves eta of eq. 14 unfloored)
            pb.viscosity_nodes.x.array[:] = np.maximum(eta, pb.rheology.floor_of_augmentation)
        pb._multipliers_at_points(False)
        result = SolveResult(converged, n, monitor.arrays(), time.perf_counter() - t0,
                             mixing.restarts if mixing is not None else 0, pb.acceleration_tolerance, s.stopping,
                             elapsed=np.asarray(monitor.elapsed), linear_solves=np.arange(1, n + 1))
        if not converged and s.raise_on_failure:
            raise ConvergenceError(
                f"augmented Lagrangian iteration did not converge in {n} iterations "
                f"(stopping on {s.stopping}, {pb.tolerance_description()}, "
                f"{pb.augmentation.describe()}); final residuals "
                + ", ".join(f"{k} = {v:.3g}" for k, v in result.final_residuals.items()), result)
        return result

    def stokes_step(self):
        """Step 1 (31)-(32): the right-hand side, back-substitution, ``u``, ``p``, and ``D(u)``, ``p`` at the DG1 nodes."""
        pb = self.problem
        b_raw = pb.operator.b_raw.array
        b_raw[:] = pb.forms.b_fixed.array
        b_raw += pb.dg1.stress_matrix @ (pb.sigma_dev.x.array - pb.augmentation.tensor * pb.gamma.x.array)
        for part in pb.coulomb_parts:
            part.add_slip_rhs(b_raw)
        x = pb.operator.solve().array
        pb.w.x.array[:] = x
        pb.u.x.array[:] = x[pb._V2W]
        p = x[pb._P2W]
        if not pb.pressure_is_determined:
            p = p - self._mean_pressure(p)
        pb.p.x.array[:] = p
        pb._D_nodes.x.array[:] = pb.dg1.strain_rate(x)
        pb._p_nodes.x.array[:] = pb.dg1.pressure(p)

    def _mean_pressure(self, p):
        # P1 mass lumped to the nodes, assembled at the first use (update_geometry does not renew it)
        if not hasattr(self, "_p_mass"):
            self._p_mass = fem.assemble_vector(fem.form(ufl.TestFunction(self.problem.P) * ufl.dx)).array.copy()
        return float(self._p_mass @ p / self._p_mass.sum())

    def friction_step(self, relax, omega_n):
        """Steps 2-3 on the Coulomb parts: (34) and the sigma_T update; returns their :class:`FrictionResiduals`.

        ``relax``: relax sigma_n from its last value with the factor ``omega_n``."""
        pb = self.problem
        total = FrictionResiduals()
        if not pb.coulomb_parts:
            return total
        reaction, x = pb.operator.reaction(), pb.operator.x.array
        offset = 0
        for part in pb.coulomb_parts:
            total = total.combined(part.local_step(
                reaction[offset:offset + len(part.normal_dofs)], x, omega_n, relax))
            offset += len(part.normal_dofs)
        return total

"""Settings and results of the augmented Lagrangian iteration (Appendix 7): the one owner of its rules."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np

from solver.alg.acceleration import ACCELERATORS
from solver.errors import require, require_field_types, require_positive

#: Factorisations of the step-1 operator (:mod:`solver.alg.operator`): LDL^T of the symmetric matrix, or LU.
FACTORISATIONS = ("ldlt", "lu")

#: The choices of the augmentation parameter field (:mod:`solver.alg.augmentation`).
AUGMENTATIONS = ("local", "uniform")
#: Rules of the default r_f (:mod:`solver.alg.friction_rules`).
FRICTION_AUGMENTATIONS = ("volume", "spectral")
#: Stopping rules of one solve (:mod:`solver.alg.residuals`): optimality residuals, or the paper's increments.
STOPPING_RULES = ("residuals", "increments")
#: Where the local step acts (:class:`solver.alg.forms.DG1Projection`): a degree-2 rule's points, or the vertices.
MULTIPLIER_POINTS = ("gauss", "vertices")
#: The step solvers: the paper's augmented Lagrangian iteration, or the semismooth Newton augmented Lagrangian
#: method of :mod:`solver.alg.newton` (same discrete problem).
STEP_SOLVERS = ("alg", "newton")


@dataclass(frozen=True)
class AlgorithmSettings:
    """Parameters of the step solver: the augmented Lagrangian iteration (ALG) or the Newton step solver.

    Attributes:
        step_solver: ``"alg"`` (the decomposition-coordination / augmented
            Lagrangian iteration of Appendix 7, :mod:`solver.alg.problem`) or
            ``"newton"`` (:mod:`solver.alg.newton`: each augmented Lagrangian
            sub-problem solved by a semismooth Newton method; it solves the
            same discrete problem, needs ``multiplier_points = "gauss"`` and
            ``stopping = "residuals"``, and uses ``residual_tol``,
            ``max_iterations`` (a cap on its Newton steps) and the local
            augmentation as the scale of its own; the ALG's ``r``,
            ``accelerator``, ``pressure_relaxation``,
            ``normal_stress_relaxation``, ``min_iterations`` and
            ``factorisation`` do not apply to it).
        r: augmentation parameter in Pa s.  ``None``: the rheology's
            reference viscosity (constant ``eta``, or ``max(eta_min, 1 Pa s)``
            for mu(I)).  With a pressure-dependent yield limit the iteration
            is a fixed point, not a convex minimisation: the step-1 pressure
            carries an error of order ``r ||D(u) - gamma||`` into kappa(p), and
            it diverges for ``r`` much larger than the viscosity (measured:
            Drucker–Prager layer, eta = 1 Pa s, converges for r = 1, 10
            (traction sides), diverges for r = 100).
        augmentation: ``"local"`` (r set node by node at each step from the
            viscosity, the cell height and dt, constant on each cell;
            :mod:`solver.alg.augmentation`)
            or ``"uniform"`` (``r`` everywhere, the paper's scheme).
        friction_augmentation: the rule of the r_f of a Coulomb part that
            neither its condition nor ``r_f`` sets (:mod:`solver.alg.friction_rules`):
            ``"volume"`` (the boundary term weighing like the volume term:
            ``r / h_b`` with a uniform ``r``, ``h_b`` the mean facet length of
            the part; ``r_c / h_c`` cell by cell with the local augmentation)
            or ``"spectral"`` (facet by facet, the geometric mean of the
            extreme curvatures of the slip velocity's sub-problem from the
            facet length and the depth of material above it:
            :func:`solver.alg.augmentation.spectral_friction_augmentation`).
        r_f: friction augmentation parameter in Pa s/m for the Coulomb
            parts that do not set their own; ``None``: the rule of
            ``friction_augmentation``.
        residual_tol: the tolerance of ``stopping="residuals"``
            (dimensionless): every residual force per unit mass
            (:mod:`solver.alg.residuals`) below ``residual_tol * g``
            (``residual_tol * U^2 / L`` without gravity), every node balanced
            to ``residual_tol`` of gravity, and every compatibility gap (a
            velocity) below ``residual_tol * U`` (m/s, ``U`` the velocity
            scale below).  Not used by ``"increments"``.
        increment_tol: the tolerance of ``stopping="increments"``
            (dimensionless): every relative L2 increment of the iterates
            below ``increment_tol``.  Not used by ``"residuals"``.
        stopping: ``"residuals"`` (the optimality conditions, node by node)
            or ``"increments"`` (the paper's: relative L2 changes of the
            iterates, Appendix 7.2), see :mod:`solver.alg.residuals`.
        max_iterations: iteration limit of one solve.
        min_iterations: iterations always performed.
        velocity_scale, strain_rate_scale, stress_scale: absolute floors
            (m/s, 1/s, Pa) of the relative criteria, so that a material at
            rest converges: ``None`` derives them from gravity and the
            domain size ``L = sqrt(area)``: ``U = sqrt(g L)``,
            ``D = U / L``, ``S = rho g L``; with zero gravity from the
            boundary data: ``U`` the largest speed of the ``Velocity``
            parts (required otherwise), ``D = U / L``, ``S = eta D``.
        accelerator: ``"none"`` (the paper's ALG2, the reference) or
            ``"nesterov"`` (Nesterov's extrapolation of the multipliers with
            adaptive restart, the fast ADMM of Goldstein et al. 2014), see
            :mod:`solver.alg.acceleration`; the same fixed point.  A solve
            starts from the multipliers of the last solve.
        factorisation: ``"ldlt"`` (MUMPS LDL^T of the symmetric step-1
            operator: half the cost of LU) or ``"lu"``; the same solution to
            round-off (:mod:`solver.alg.operator`).
        multiplier_points: where sigma', gamma and the local step (33) live:
            ``"gauss"`` (the three points of the degree-2 rule, exact for the
            forms of step 1: one discrete augmented Lagrangian, a resting
            mass stays at rest) or ``"vertices"`` (the paper's, the DG1
            dofs); see :class:`solver.alg.forms.DG1Projection`.
        raise_on_failure: raise :class:`ConvergenceError` when ``max_iterations``
            is reached; otherwise return a result flagged ``converged=False``.
        pressure_relaxation: omega in (0, 1]: step 2 evaluates kappa and
            eta at ``p_bar <- p_bar + omega (p^{k,n} - p_bar)`` instead of
            ``p^{k,n}``.  1 is the paper's scheme; a converged iteration has
            ``p_bar = p^k`` for any omega, so the fixed point is the same,
            but omega < 1 damps the feedback of the pressure on the yield limit.
        normal_stress_relaxation: the same for the normal stress of the
            Coulomb threshold (34): ``sigma_n <- sigma_n + omega_n (R_n -
            sigma_n)`` with ``R_n`` the reaction of the iterate; 1 (the
            paper's scheme) uses the reaction itself.  Either way a node whose
            residual ``R_n - sigma_n`` changed sign takes a secant step
            (:func:`solver.alg.coulomb.threshold_normal_stress`: the cycle of
            a front node under a high mu_C, where the threshold ``mu_C |sigma_n|``
            amplifies each swing of the reaction); below 1 the other nodes are damped.
    """

    r: Optional[float] = None
    r_f: Optional[float] = None
    residual_tol: float = 1e-6
    increment_tol: float = 1e-6
    stopping: str = "increments"
    max_iterations: int = 5000
    min_iterations: int = 1
    velocity_scale: Optional[float] = None
    strain_rate_scale: Optional[float] = None
    stress_scale: Optional[float] = None
    raise_on_failure: bool = True
    pressure_relaxation: float = 1.0
    normal_stress_relaxation: float = 1.0
    accelerator: str = "none"
    factorisation: str = "ldlt"
    multiplier_points: str = "gauss"
    augmentation: str = "uniform"
    friction_augmentation: str = "volume"
    step_solver: str = "alg"

    def __post_init__(self):
        require_field_types(self)
        for key in ("r", "r_f", "velocity_scale", "strain_rate_scale", "stress_scale"):
            value = getattr(self, key)
            if value is not None:
                require_positive(key, value)
        require_positive("residual_tol", self.residual_tol)
        require_positive("increment_tol", self.increment_tol)
        require(isinstance(self.max_iterations, int) and self.max_iterations >= 1,
                "max_iterations", self.max_iterations, "must be an integer >= 1")
        require(isinstance(self.pressure_relaxation, (int, float)) and 0 < self.pressure_relaxation <= 1,
                "pressure_relaxation", self.pressure_relaxation, "must be in (0, 1]")
        require(isinstance(self.normal_stress_relaxation, (int, float)) and 0 < self.normal_stress_relaxation <= 1,
                "normal_stress_relaxation", self.normal_stress_relaxation, "must be in (0, 1]")
        require(isinstance(self.min_iterations, int) and 1 <= self.min_iterations <= self.max_iterations,
                "min_iterations", self.min_iterations, "must be an integer in [1, max_iterations]")
        require(self.accelerator in ACCELERATORS, "accelerator", self.accelerator, f"must be one of {ACCELERATORS}")
        require(self.stopping in STOPPING_RULES, "stopping", self.stopping, f"must be one of {STOPPING_RULES}")
        require(self.multiplier_points in MULTIPLIER_POINTS, "multiplier_points", self.multiplier_points,
                f"must be one of {MULTIPLIER_POINTS}")
        require(self.augmentation in AUGMENTATIONS, "augmentation", self.augmentation,
                f"must be one of {AUGMENTATIONS}")
        require(self.friction_augmentation in FRICTION_AUGMENTATIONS, "friction_augmentation",
                self.friction_augmentation, f"must be one of {FRICTION_AUGMENTATIONS}")
        require(self.factorisation in FACTORISATIONS, "factorisation", self.factorisation,
                f"must be one of {FACTORISATIONS}")
        require(self.step_solver in STEP_SOLVERS, "step_solver", self.step_solver, f"must be one of {STEP_SOLVERS}")
        if self.step_solver == "newton":
            require(self.multiplier_points == "gauss", "multiplier_points", self.multiplier_points,
                    "step_solver 'newton' solves the problem of the degree-2 rule's points: must be 'gauss'")
            require(self.stopping == "residuals", "stopping", self.stopping,
                    "step_solver 'newton' stops on the optimality residuals: must be 'residuals'")


@dataclass
class SolveResult:
    """Outcome of one ALG solve.

    ``residuals[name]`` is the history (one value per iteration) of each
    measure of :mod:`solver.alg.residuals`: the optimality residuals
    (:data:`~solver.alg.residuals.OPTIMALITY_RESIDUALS`, m/s, max norms)
    and the paper's relative increments
    (:data:`~solver.alg.residuals.INCREMENTS`); ``stopping`` says which
    decided, ``acceleration_tolerance`` (m/s^2) is the bound of the residuals.
    """

    converged: bool
    iterations: int
    residuals: Dict[str, np.ndarray]
    wall_time: float
    restarts: int = 0   # restarts of Nesterov's extrapolation; for the Newton solver, its reductions of beta
    acceleration_tolerance: float = float("nan")
    stopping: str = "increments"
    outer_iterations: int = 0   # the Newton solver's multiplier updates (0 for the ALG)
    #: at each entry of the histories: seconds since the solve began, and the linear solves (factorisations
    #: and back-substitutions) made so far in it
    elapsed: Optional[np.ndarray] = None
    linear_solves: Optional[np.ndarray] = None

    @property
    def final_residuals(self):
        return {k: float(v[-1]) if len(v) else 0.0 for k, v in self.residuals.items()}

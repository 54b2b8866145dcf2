"""Recovery of a collapse run: the remedies of a failed time step, their limits and their counts.

A time step (eqs. 26-30, in the four parts of :mod:`solver.collapse.simulation`)
can fail in two places, and each has its remedies, tried in this order
(each counted in the run's metrics, :data:`~solver.fields.RUN_EVENTS`):

- Part 2, the ALG iteration (Appendix 7, eqs. 31-34), does not meet its
  tolerance within ``max_iterations``, or the velocity or pressure is not finite.  The
  step is retried from the state it started from, first on a fresh mesh
  with the normal stress of the Coulomb threshold relaxed
  (:data:`RETRY_NORMAL_STRESS_RELAXATION`: the converged step is a solution
  of the same discrete problem; the cycle of a front node that sticks and
  slips in turn under a high mu_b is broken in every solve by the secant step
  of :func:`solver.alg.coulomb.threshold_normal_stress`), then as two steps of dt/2 (inertia rho/dt
  makes the step-1 operator better conditioned), at most
  :data:`MAX_STEP_CUTS` times (dt/8) before the run stops.  The next step
  is solved with the paper's scheme again.
- Part 3, the Lagrangian move ``x^k = x^{k-1} + dt u^k``, inverts triangles
  even on a fresh mesh, or the free surface crosses itself (a thin tongue
  slides over another part of the domain: every triangle keeps its
  orientation, the mesh overlaps itself).  If the inverted triangles lie on
  the bed or the wall, free-surface material has landed there (a
  *touchdown*): the moved domain is remeshed.  Otherwise the move is split:
  by dt/2, remesh, by the remaining dt/2 with the transferred velocity (the
  Lagrangian update of each material point is unchanged), at most
  :data:`MAX_MOVE_SPLITS` times.  If this persists however short the move,
  the boundary folds onto itself below the mesh size (a tongue rolling over
  a front stuck on the bed): the fold is cut
  (:meth:`~solver.collapse.domain.MaterialDomain.fold_cut`), at most
  :data:`MAX_FOLD_CUTS` times per move.

Landing is not a remedy but part of every move (:mod:`solver.mesh.landing`):
an overhang of the front whose gap to the bed is below h_min lands in the
step it appears, on the mesh (the contact point slides to the foot of the
landed vertex) or by a remesh; the landed vertices and the area of the
pockets filled are counted (``landings``, ``landing_area``), and the area is
given back to the free surface (``area_given_back``).  Remeshing (part 4)
also fills the air notches under an overhang whose tip has landed on the
wall; those vertices are counted too (``closed_notches``).

:class:`RecoveryPolicy` decides which remedy comes next and counts those
applied; the simulation applies them.  When none is left it raises
:class:`RemediesExhausted` with the cause, which the simulation reports with
the scenario, step and time.
"""
from __future__ import annotations

import enum
from typing import Dict, NamedTuple

from solver.fields import RUN_EVENTS

#: Recovery limits: time-step halvings of one step, and move splittings of one move.
MAX_STEP_CUTS = 3
MAX_MOVE_SPLITS = 3
#: omega_n of the Coulomb normal stress in the retries of a failed step (1 is the paper's scheme).
RETRY_NORMAL_STRESS_RELAXATION = 0.3
#: Boundary folds cut in one mesh move at the shortest split.
MAX_FOLD_CUTS = 3


class Remedy(enum.Enum):
    """A remedy of the recovery; its value is the name of its counter in :data:`~solver.fields.RUN_EVENTS`."""

    RELAXED_RETRY = "relaxed_retries"
    TIME_STEP_CUT = "time_step_cuts"
    TOUCHDOWN = "touchdowns"
    SPLIT_MOVE = "split_moves"
    FOLD_CUT = "fold_cuts"
    CLOSED_NOTCH = "closed_notches"
    LANDING = "landings"


class StepFailure(Exception):
    """The solve of one (sub)step failed; the step can be retried from its initial state."""


class RemediesExhausted(Exception):
    """No remedy is left; the message is the cause the run stops for."""


class MoveBudget(NamedTuple):
    """The remedies left to one mesh move: splittings, and fold cuts at the shortest split."""

    splits_left: int
    cuts_left: int

    def after_split(self):
        return self._replace(splits_left=self.splits_left - 1)

    def after_fold_cut(self):
        return self._replace(cuts_left=self.cuts_left - 1)


def no_events() -> Dict[str, float]:
    """The counters of a run before its first step: 0 for every name of :data:`~solver.fields.RUN_EVENTS`
    (counts are int, areas float)."""
    return {name: 0 if field.units == "1" else 0.0 for name, field in RUN_EVENTS.items()}


class RecoveryPolicy:
    """Which remedy a failed step gets next, and the counts of those applied.

    ``events`` is the run's dict of counters (:func:`no_events`), kept in the
    run's state so that a checkpoint holds it.  ``normal_stress_relaxation``
    is omega_n of the step being solved: 1 (the paper's scheme) unless the
    step is being retried; the run's problems read it once per solve
    (:meth:`omega_n`: the policy takes the place of their
    :class:`~solver.alg.coulomb.SettingsNormalStressRelaxation`).  The limits are read when used, so a test can
    lower them (``monkeypatch.setattr(recovery, "MAX_MOVE_SPLITS", 0)``).
    """

    def __init__(self, events: Dict[str, float]):
        self.events = events
        self.normal_stress_relaxation = 1.0

    def omega_n(self):
        """omega_n of the solve about to run (the ``normal_stress_relaxation`` of
        :class:`~solver.alg.problem.ViscoplasticProblem`)."""
        return self.normal_stress_relaxation

    # --------------------------------------------------------- failed solves
    @staticmethod
    def step_cuts():
        """The time-step halvings allowed to one step."""
        return MAX_STEP_CUTS

    def remedy_for_failed_solve(self, failure, dt, cuts_left):
        """RELAXED_RETRY for the first failure of a step, TIME_STEP_CUT for the next ones while
        ``cuts_left``; raises :class:`RemediesExhausted` when none is left."""
        if cuts_left == 0:
            raise RemediesExhausted(f"{failure}, after a relaxed retry on a fresh mesh and cutting the time step "
                                    f"{MAX_STEP_CUTS} times to dt = {dt:g} s")
        return Remedy.RELAXED_RETRY if self.normal_stress_relaxation == 1.0 else Remedy.TIME_STEP_CUT

    # ---------------------------------------------------------- invalid moves
    @staticmethod
    def move_budget():
        """The remedies allowed to one mesh move."""
        return MoveBudget(MAX_MOVE_SPLITS, MAX_FOLD_CUTS)

    def remedy_for_invalid_move(self, move, dt, budget, touchdown):
        """TOUCHDOWN if the move only flattens triangles on the bed or the wall (``touchdown``), else
        SPLIT_MOVE while the budget allows, then FOLD_CUT; raises :class:`RemediesExhausted` when none is left."""
        if touchdown:
            return Remedy.TOUCHDOWN
        if budget.splits_left > 0:
            return Remedy.SPLIT_MOVE
        if budget.cuts_left > 0:
            return Remedy.FOLD_CUT
        raise self.move_exhausted(move, dt, budget)

    @staticmethod
    def move_exhausted(move, dt, budget):
        """The :class:`RemediesExhausted` of a move (a :class:`~solver.collapse.domain.TrialMove`) that
        neither splitting nor, with ``budget.cuts_left`` > 0, the fold cut just tried, could make valid."""
        return RemediesExhausted(
            f"{move.defects()} within one move of dt = {dt:g} s even on a fresh mesh, after splitting the move "
            f"{MAX_MOVE_SPLITS} times"
            + (f" and cutting {MAX_FOLD_CUTS} boundary folds" if budget.cuts_left == 0 else
               " (not a fold of the free surface that can be cut)"))

    # ----------------------------------------------------------------- counts
    def applied(self, remedy: Remedy, times=1):
        """Count ``times`` applications of ``remedy``; a relaxed retry also relaxes the normal stress."""
        self.events[remedy.value] += times
        if remedy is Remedy.RELAXED_RETRY:
            self.normal_stress_relaxation = RETRY_NORMAL_STRESS_RELAXATION

    def fold_cut(self, area_change):
        """Count one fold cut that added ``area_change`` (m^2; negative: material cut off)."""
        self.applied(Remedy.FOLD_CUT)
        self.events["fold_cut_area"] += area_change

    def remeshed(self, polygon):
        """Count what the :class:`~solver.collapse.domain.RemeshPolygon` of a remesh did to the boundary."""
        self.applied(Remedy.CLOSED_NOTCH, polygon.closed_notches)
        self._count_landing(polygon.landed, polygon.landing_area, polygon.area_given_back)
        self.events["remesh_surface_change"] += polygon.surface_change

    def landed(self, landing):
        """Count a :class:`~solver.mesh.landing.Landing` made on the mesh (its whole area given back)."""
        self._count_landing(landing.landed, landing.filled_area, -landing.filled_area)

    def _count_landing(self, vertices, filled_area, given_back):
        self.applied(Remedy.LANDING, vertices)
        self.events["landing_area"] += filled_area
        self.events["area_given_back"] += given_back

    def counts(self):
        """The counters as metrics: int for counts, float for areas."""
        return {name: (int if field.units == "1" else float)(self.events[name]) for name, field in RUN_EVENTS.items()}

    def end_step(self):
        """The next step is solved with the paper's scheme again."""
        self.normal_stress_relaxation = 1.0

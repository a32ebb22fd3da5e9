"""The optimizers as scenario data: CHOMP and Drake's kinematic trajectory optimization
(``optimizer``, chosen by ``kind``) and the complete planner behind the list (``fallback``)."""

from __future__ import annotations

import importlib
from typing import Annotated, Literal

from pydantic import Field, field_validator, model_validator

from toolbox.manipulation.bounds import (
    MAX_ITERATIONS,
    MAX_QUERIES,
    MAX_SCENE_M,
    MAX_TIME_S,
    AsTuple,
    Length,
)
from toolbox.manipulation.scene.family_config import (
    RangeModel,
)
from toolbox.scenario.schema import StrictModel


class FallbackConfig(StrictModel):
    """The complete planner behind the list: OMPL RRTConnect with proven edges, which a query
    (``plan()``, ``python -m toolbox.plan``) falls back on when every listed seed fails, and
    which a run evaluates on every scene as the reference action ``rrt_connect`` when
    ``enabled``; its path goes through the same post-processing and certificate as every other
    result."""

    enabled: bool = Field(default=True, description="Evaluate RRTConnect on every scene of a run as the reference action rrt_connect (a query falls back on it either way).")
    max_queries: int = Field(default=20000, ge=1, le=MAX_QUERIES)
    """Budget of collision queries (state checks plus edge-proof queries) after which the
    planner gives up: the limit that binds, so that a plan does not depend on load (a failing
    plan takes about 2.4 s on one quiet core of a 2-core machine). At most 1e7."""
    edge_queries: int = Field(default=400, ge=1, le=MAX_QUERIES)
    """Queries one motion's proof may use; a motion that needs more counts as invalid."""
    time_limit_s: float = Field(default=60.0, gt=0.0, le=MAX_TIME_S)
    """A wall-clock safety net; the status says so when it fires (results then depend on load).
    At most an hour."""
    range_rad: float | None = Field(default=None, gt=0.0, le=1000.0)
    """RRTConnect's extension step; None keeps OMPL's (a fifth of the space's extent, ~2.7 rad),
    which solved more cabinet scenes of the default families than 0.2–1.0 rad."""


Duration = Annotated[float, Field(gt=0.0, le=86_400.0)]


class ChompConfig(StrictModel):
    """Numpy CHOMP: covariant gradient descent, finite-difference smoothness metric, obstacle
    cost on link spheres against analytic box distances. The default optimizer: measured in
    ``benchmarks/seed_evaluation.py`` at ~30-50x the seeds/s of ``kinematic_trajopt``.

    Measured on the quickstart scenes: 91% of the runs that end collision-free are clear of obstacles within 10
    iterations and 96% within 20 (60 allowed); more iterations barely change which seeds
    succeed, they only make failing runs slower.
    """

    kind: Literal["chomp"] = "chomp"
    max_iterations: int = Field(default=20, ge=1, le=MAX_ITERATIONS, description="Largest number of CHOMP iterations per seed; at most 10000, and max_iterations x seeds.n_waypoints x (1 + edge_samples) at most 5e6 (MAX_OPTIMIZER_WORK: about five minutes per seed).")
    time_limit_s: float = Field(default=10.0, gt=0.0, le=MAX_TIME_S)
    """A wall-clock safety net only (20 iterations take 20–60 ms on one core of a 2-core machine): the iteration budget
    binds; when the net fires the status says so (results then depend on load). At most an hour."""
    step_size: float = Field(default=0.05, gt=0.0, le=1e6)
    """Scale of the covariant step A⁻¹∇ (A⁻¹ unnormalized); at most 1e6 (``max_step_rad`` caps each step)."""
    smoothness_weight: float = Field(default=0.05, ge=0.0, le=1e6, description="Weight of the smoothness term in CHOMP's gradient; at most 1e6.")
    obstacle_weight: float = Field(default=1.0, ge=0.0, le=1e6, description="Weight of the obstacle-cost term in CHOMP's gradient; at most 1e6.")
    epsilon_m: float = Field(default=0.06, gt=0.0, le=MAX_SCENE_M)
    """Clearance below which a sphere pays obstacle cost (CHOMP's ε)."""
    max_step_rad: float = Field(default=0.12, gt=0.0, le=1000.0)
    """Largest change of any waypoint in one iteration."""
    edge_samples: int = Field(default=0, ge=0, le=16)
    """Configurations sampled inside every edge whose obstacle gradient is spread onto the
    edge's two waypoints by their interpolation weights: CHOMP then sees an edge that cuts
    through a thin obstacle between two clear waypoints (a shelf board, a cage bar). 0: the
    waypoints only (each sample adds about one waypoint's cost per iteration)."""
    self_collision_weight: float = Field(default=0.0, ge=0.0, le=1e6)
    """Weight of a self-collision term that keeps pairs of the arm's spheres apart by
    ``self_collision_epsilon_m`` (pairs on different links whose bodies the checker does not
    filter and that never overlap at sampled self-collision-free configurations, the base's
    spheres included; :mod:`toolbox.manipulation.optimize.self_collision`); with it, early stopping also
    needs every pair ``early_stop_clearance_m`` apart. 0: no self-collision term."""
    self_collision_epsilon_m: float = Field(default=0.02, gt=0.0, le=MAX_SCENE_M)
    """Distance below which a sphere pair pays self-collision cost (the term's ε)."""
    early_stop: bool = True
    """Stop once every sphere clears every obstacle (and, with the self-collision term, every
    pair of spheres the other) by ``early_stop_clearance_m`` at the waypoints,
    at the edge samples (``edge_samples``) and at the edge midpoints (CHOMP's own model; the
    certificate still decides success)."""
    early_stop_clearance_m: Length = Field(default=0.015, description="Clearance every sphere must keep from every box for early_stop to end a run, in metres.")
    early_stop_ends: bool = False
    """Let the fixed ends lower the clearance early stopping asks for: to at most the smaller
    of the start's and the goal's own clearance (CHOMP's model, obstacles and pairs) less half
    its size. Without it a run whose goal sits closer than ``early_stop_clearance_m`` to an
    obstacle can never stop early: it spends its whole budget however clear it already is."""
    stall_iterations: int = Field(default=0, ge=0, le=MAX_ITERATIONS)
    """Stop a run once its obstacle cost (the self-collision term's included, over the
    waypoints and the edge samples) has not fallen below ``1 − stall_improvement`` times the
    cost it had when it last did, for this many iterations: a run stuck in a local minimum then
    stops instead of spending its whole budget (a run already at zero cost that early stopping
    did not end stops too; the certificate still decides success). 0: never. At most 10000."""
    stall_improvement: float = Field(default=0.01, gt=0.0, lt=1.0)
    """The relative fall of the obstacle cost that counts as progress for ``stall_iterations``."""
    kernel: Literal["numpy", "numba"] = "numba"
    """How CHOMP's hot path is computed: ``numba`` (the default: compiled loops
    for the link poses, sphere centres, obstacle and self-collision terms and the chain rule,
    :mod:`toolbox.manipulation.optimize.kernels`, :mod:`toolbox.manipulation.optimize.chain_kernels`;
    the same pairs measured in the same order, equal to rounding; compiled once per machine
    into numba's cache) or ``numpy`` (the reference the tests compare with). Not in the
    evaluation key: stored evaluations and saved models serve either. ``numba`` needs numba to
    import."""

    @field_validator("kernel")
    @classmethod
    def _kernel_installed(cls, kernel: str) -> str:
        if kernel == "numba":
            try:
                importlib.import_module("numba")
            except ImportError as exc:  # not installed, or built for another numpy
                raise ValueError(f"numba cannot be imported ({type(exc).__name__}: {exc}); "
                                 "install it (pip install numba) or use kernel: numpy") from None
        return kernel


class KinematicTrajoptConfig(RangeModel):
    """Drake ``KinematicTrajectoryOptimization`` solved by SNOPT, always with limits."""

    kind: Literal["kinematic_trajopt"] = "kinematic_trajopt"
    max_iterations: int = Field(default=100, ge=1, le=MAX_ITERATIONS)
    """SNOPT major iterations: the limit that bounds the time (200 let single solves run to
    ~6 s on one core of a 2-core machine). At most 10000."""
    max_minor_iterations: int = Field(default=2000, ge=1, le=1_000_000)
    """SNOPT minor iterations (all major iterations together); at most 1e6."""
    time_limit_s: float = Field(default=30.0, gt=0.0, le=MAX_TIME_S)
    """A wall-clock safety net only: the iteration limits bind; when it fires the status says
    so (results then depend on the machine's load). At most an hour."""
    num_control_points: int = Field(default=10, ge=4, le=1000, description="Control points of the optimized B-spline trajectory; at most 1000 (SNOPT's problem grows with their square).")
    spline_order: int = Field(default=4, ge=2, le=10, description="Order of the B-spline (4 = cubic); at most 10, and below num_control_points.")
    num_collision_samples: int = Field(default=25, ge=2, le=10_000, description="Evenly spaced interior path points where the minimum-distance constraint is imposed; at most 10000 (one distance query each per iteration).")
    min_distance_m: Length = Field(default=0.03, description="Minimum distance between bodies required at the collision samples, in metres.")
    influence_distance_m: float = Field(default=0.08, gt=0.0, le=MAX_SCENE_M, description="Distance below which body pairs enter the minimum-distance constraint, in metres (above min_distance_m).")
    max_velocity_rad_s: float = Field(default=1.0, gt=0.0, le=1000.0, description="Joint velocity bound, in rad/s; it also sets the initial duration guess. At most 1000.")
    duration_range_s: Annotated[tuple[Duration, Duration], AsTuple] = Field(default=(0.5, 30.0), description="Allowed (low, high) trajectory duration, in seconds, each positive and at most a day; the initial guess is clipped to it.")

    @model_validator(mode="after")
    def _spline_fits(self) -> KinematicTrajoptConfig:
        if self.spline_order > self.num_control_points:
            raise ValueError(f"spline_order: a B-spline of order {self.spline_order} needs at "
                             f"least as many control points; num_control_points is "
                             f"{self.num_control_points}")
        return self


Optimizer = Annotated[ChompConfig | KinematicTrajoptConfig, Field(discriminator="kind")]



"""The integrated simulator: a world built from parts, stepped at a fixed ``dt``.

:class:`World` joins the pipeline of the thesis (Fig. 1.2, Ch. 3). Each of its parts is an
object with a documented protocol, and the thesis's method is the reference implementation
of each:

* perimeters and their motion: a :class:`perimctl.PerimeterSet` whose motion models follow
  the :class:`perimctl.MotionModel` protocol;
* the team and its vehicle: a :class:`perimctl.Team` whose vehicle follows
  :class:`perimctl.VehicleModel` (reference: :class:`perimctl.Unicycle`; also
  :class:`perimctl.Drone`, :class:`perimctl.Car` and a mixed :class:`perimctl.Fleet`, whose
  default parts are those of :mod:`perimctl.navigation.fleet`);
* the tracking controller, :class:`perimctl.Controller` (reference:
  :class:`perimctl.TangentLinearController`; also :class:`perimctl.DeLucaController`);
* the transit planner, :class:`perimctl.TransitPlanner` (reference:
  :class:`perimctl.StraightLineTransit`);
* the allocation policy, :class:`perimctl.AllocationPolicy` (reference:
  :class:`perimctl.GreedyAllocation`, Sec. 3.2, with exit-point swaps, Sec. 3.3.5; also
  :class:`perimctl.OptimalAllocation`);
* collision avoidance, :class:`perimctl.CollisionAvoidance` (reference:
  :class:`perimctl.AvoidanceConfig`, Algorithm 6 with the proven clearance layer).

At every step ``k`` (time ``t_k = k dt``) :meth:`World.step`

1. decides every robot's phase and reference (transit to the entry point, tracking of the
   moving reference along its perimeter, Sec. 3.3.2-3.3.4), asks the controller (tracking
   robots) and the transit planner (robots in transit) for commands, lets the vehicle
   saturate them and collision avoidance adjust them, and records the row ``k`` of the log;
2. moves the robots with the vehicle model (the exact unicycle step, Eq. 3.8-3.9);
3. advances the perimeter set (motion models, refit, merge, split; Sec. 3.1.3-3.1.4) every
   ``update_interval`` seconds, carrying every tracking robot's reference onto its
   refitted curve;
4. on merge/split events maps each robot to its successor perimeter and asks the
   allocation policy to reallocate (Sec. 3.2.4); a robot that keeps its (successor) task
   keeps its reference, the others start a new transit;
5. updates the visited knot samples of tracking robots and, at an exit point of its
   perimeter, asks the policy whether the robot swaps (Sec. 3.3.5, Eq. 3.27).

The world decides at construction how its steps are computed and shows it as
:attr:`World.plan` (:class:`perimctl.StepPlan`): with only built-in parts, step 1-2 is one
compiled kernel call for the whole team (:mod:`perimctl.sim._engine`); a user's own part runs
as Python, once per step for the robots it concerns, through the methods its base class
declares (:class:`perimctl.ControllerBase`, ...). ``analysis/bench_simulation.py`` measures
the speed.

Examples
--------
A world from a scenario file, run for one simulated second:

>>> import perimctl as pc
>>> res = pc.World.from_scenario(pc.load_scenario("single_circle")).run(duration=1.0)
>>> res.poses.shape, res.phase_names
((21, 1, 3), ('idle', 'transit', 'tracking'))

The same world from parts, stepped from outside:

>>> import numpy as np
>>> per = pc.Perimeter(pc.circle(n=60, radius=3.0), name="C", degree=5)
>>> world = pc.World(pc.PerimeterSet([per], merge_distance=0.5, split_delta=0.5, fov_area=3.14),
...                  pc.Team([[5.0, 0.0, np.pi]]), dt=0.05)
>>> for _ in range(40):
...     state = world.step()
>>> round(state.t, 2), state.phase_names
(2.0, ('transit',))
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .._kernels.avoidance import avoid_params, pair_radius
from .._kernels.navigation import navigation_params
from .._kernels.team import StepParams
from .._validate import positive as _positive
from ..allocation import AllocationBase, AllocationPolicy
from ..errors import InputError
from ..navigation import (
    AvoidanceBase,
    AvoidanceConfig,
    BoundaryFeedforwardController,
    CBFConfig,
    CBFSafetyFilter,
    Controller,
    ControllerBase,
    DeLucaController,
    GuidingFieldController,
    HazardAwareTransit,
    PerimeterAwareController,
    StraightLineTransit,
    TangentLinearController,
    TrackerConfig,
    TransitBase,
    TransitPlanner,
    Unicycle,
    VehicleBase,
)
from ..perimeter import PerimeterSet
from ._engine import Engine, SimulationError, _exit_table
from .idleness import IdlenessConfig
from .plan import PartPlan, StepPlan, WorldStart
from .result import SimulationResult
from .scenario import Scenario, ScenarioError
from .scenario.parts import default_policy
from .scenario.schema import PerimeterSettings, SimulationSettings
from .spacing import SpacingConfig
from .state import WorldState
from .team import Team

__all__ = ["SimulationError", "World"]

ProgressCallback = Callable[[int, int], None]

_FROM_TRACKER: Any = object()  # sentinel: "the avoidance of the tracker configuration"
_IDLENESS = IdlenessConfig()  # the default measurement of boundary idleness
# the settings' defaults are the scenario records' (one place for each default)
_SIMULATION, _PERIMETER = SimulationSettings(), PerimeterSettings()


class World:
    """A simulation of perimeter surveillance, built from parts and stepped at a fixed ``dt``.

    Parameters
    ----------
    perimeters : PerimeterSet
        The hazard regions with their motion models (:class:`perimctl.PerimeterSet`); a
        world of a scenario file comes from :meth:`from_scenario`.
    team : Team
        Start poses, names, body size and vehicle model of the robots.
    controller : Controller, optional
        Tracking law (a ``command`` that accepts a ``robots`` keyword also gets the team
        indices of its rows, for a law with a state per robot). Default:
        :class:`TangentLinearController` (or :class:`DeLucaController` when
        ``tracker.nonlinear``) with the default gain schedule.
    transit : TransitPlanner, optional
        How robots drive to their entry points (with a ``robots`` keyword, as the
        controller). Default: :class:`StraightLineTransit` with the
        tracker's ``transit_speed`` and ``heading_gain``.
    allocation : AllocationPolicy, optional
        Who covers which perimeter, at the start, at merges and splits and at exit points.
        Default: :class:`perimctl.GreedyAllocation` (the thesis's greedy allocation with
        exit-point swaps).
    avoidance : AvoidanceConfig, CBFConfig, CollisionAvoidance or None, optional
        Collision avoidance between robots (default: the tracker's, i.e. Algorithm 6 with
        the default tuning); a :class:`perimctl.CBFConfig` is the barrier-function safety
        filter of a unicycle team (:class:`perimctl.CBFSafetyFilter`, its counters in
        ``world.avoidance.stats``); None switches it off.
    tracker : TrackerConfig, optional
        Reference speed along the perimeter, the transit/tracking switching distances and
        the reference governor. Its ``nonlinear``, ``transit_speed``, ``heading_gain`` and
        ``avoidance`` fields only choose the defaults of the parts above.
    dt : float
        Step (s).
    duration : float
        Default duration of :meth:`run` (s).
    update_interval : float
        Perimeters move and are refitted every this many seconds (a whole number of steps).
    snapshot_interval : float
        Perimeter samples are stored in the result this often (s), and at every event.
    name : str
        Name of the run (in the result and in error messages).
    spacing : SpacingConfig or None, optional
        Keep the robots that share a perimeter evenly spaced (a controller on their
        reference speeds, :mod:`perimctl.sim.spacing`); default None (the thesis: one
        reference speed for all).
    idleness : IdlenessConfig or None, optional
        How boundary idleness is measured (:mod:`perimctl.sim.idleness`; default: 64
        points per perimeter, observed at the first perimeter update of every simulated
        second and at every event, the team's field of view); None: not measured.

    Raises
    ------
    InputError
        On a bad part or setting (one line naming it), e.g. a reference speed not below the
        vehicle's top speed, or a built-in unicycle part with another vehicle.

    Attributes
    ----------
    team, controller, transit, allocation, avoidance, tracker
        The parts (``tracker`` with the fields the parts resolved).
    plan : StepPlan
        Which part serves which robots, compiled or in Python (:mod:`perimctl.sim.plan`).
    start : WorldStart
        The allocation, exit points and curve tables every run starts from.
    robot : RobotParams or None
        Limits and body of a unicycle team (None for other vehicles).
    schedule : GainSchedule
        The gain schedule of the built-in controller.
    """

    def __init__(
        self,
        perimeters: PerimeterSet,
        team: Team | None = None,
        *,
        controller: Controller | PerimeterAwareController | None = None,
        transit: TransitPlanner | None = None,
        allocation: AllocationPolicy | None = None,
        avoidance: Any = _FROM_TRACKER,
        tracker: TrackerConfig | None = None,
        dt: float = _SIMULATION.dt,
        duration: float = _SIMULATION.duration,
        update_interval: float = _PERIMETER.update_interval,
        snapshot_interval: float = _SIMULATION.snapshot_interval,
        name: str = "world",
        idleness: IdlenessConfig | None = _IDLENESS,
        spacing: SpacingConfig | None = None,
    ) -> None:
        if isinstance(perimeters, Scenario):
            raise InputError(
                "perimeters", "is a Scenario: build its world with World.from_scenario(scenario)"
            )
        if not isinstance(perimeters, PerimeterSet):
            raise InputError("perimeters", "must be a PerimeterSet (a scenario: from_scenario)")
        if not isinstance(team, Team):
            raise InputError("team", "must be a Team")
        tr = self._settings(
            team, tracker=tracker, dt=dt, duration=duration, update_interval=update_interval,
            snapshot_interval=snapshot_interval, name=name, idleness=idleness, spacing=spacing,
        )  # fmt: skip
        controller, transit, avoidance = self._default_parts(
            tr, controller=controller, transit=transit, avoidance=avoidance
        )
        self._set0 = perimeters.copy()  # every run starts from a copy
        self.seed = perimeters.seed
        self.plan = self._plan(
            tr, controller=controller, transit=transit, allocation=allocation,
            avoidance=avoidance,
        )  # fmt: skip
        # deterministic start-up work, done once per world (not per run)
        self.start = _start(self._set0, team, self.plan.allocation.hooks, swaps=self.plan.swaps)
        self._engine: Engine | None = None

    # ------------------------------------------------------------------ construction

    def _settings(
        self,
        team: Team,
        *,
        tracker: TrackerConfig | None,
        dt: float,
        duration: float,
        update_interval: float,
        snapshot_interval: float,
        name: str,
        idleness: IdlenessConfig | None,
        spacing: SpacingConfig | None,
    ) -> TrackerConfig:
        """Check and store the settings; returns the tracker configuration as given."""
        self.name = str(name)
        self.scenario: Scenario | None = None
        self.dt = _positive("dt", dt)
        self.duration = _positive("duration", duration)
        if self.duration < self.dt:
            raise InputError("duration", f"{self.duration:g} s is shorter than dt")
        self.snapshot_interval = _positive("snapshot_interval", snapshot_interval)
        ui = _positive("update_interval", update_interval)
        every = round(ui / self.dt)
        if every < 1 or abs(every * self.dt - ui) > 1e-9 * max(1.0, ui):
            raise InputError(
                "update_interval", f"{ui:g} s must be a whole number (>= 1) of steps dt = {dt:g} s"
            )
        self.update_interval, self.update_every = ui, int(every)
        self.idleness, self._idle_every = _idleness_setting(idleness, self.dt, int(every))
        self.team = team
        tr = TrackerConfig() if tracker is None else tracker
        if not isinstance(tr, TrackerConfig):
            raise InputError("tracker", "must be a TrackerConfig")
        if tr.speed >= team.v_max:
            raise InputError(
                "tracker.speed",
                f"{tr.speed} m/s must be below v_max = {team.v_max} m/s to let robots catch up",
            )
        if spacing is not None and not isinstance(spacing, SpacingConfig):
            raise InputError("spacing", "must be a SpacingConfig or None")
        if spacing is not None and tr.speed * (1 + spacing.max_change) >= team.v_max:
            raise InputError(
                "spacing.max_change",
                f"reference speeds up to {tr.speed * (1 + spacing.max_change):g} m/s must stay "
                f"below v_max = {team.v_max:g} m/s",
            )
        self.spacing = spacing
        return tr

    def _default_parts(
        self, tr: TrackerConfig, *, controller: Any, transit: Any, avoidance: Any
    ) -> tuple[Any, Any, Any]:
        """The controller, transit planner and avoidance layer the world runs (the parts
        given, else the defaults: the thesis's, or a built-in model's own)."""
        team = self.team
        vehicle = team.vehicle
        if VehicleBase.of(vehicle).designed_parts:  # the model's own (designed) parts
            controller, transit, avoidance = _model_parts(
                team, tr, controller=controller, transit=transit,
                avoidance=None if avoidance is None else (
                    tr.avoidance if avoidance is _FROM_TRACKER else avoidance),
            )  # fmt: skip
            slowest = float(np.min(team.speeds))
            if tr.speed >= slowest:
                raise InputError(
                    "tracker.speed",
                    f"{tr.speed} m/s must be below every robot's v_max (slowest {slowest} m/s)",
                )
        if controller is None:
            controller = DeLucaController() if tr.nonlinear else TangentLinearController()
        if transit is None:
            transit = StraightLineTransit(speed=tr.transit_speed, heading_gain=tr.heading_gain)
        if avoidance is _FROM_TRACKER:
            avoidance = tr.avoidance
        if isinstance(avoidance, CBFConfig):  # the barrier filter of the unicycle team
            if type(vehicle) is not Unicycle:
                raise InputError(
                    "avoidance", f"the CBF safety filter is for unicycle teams, not "
                    f"{type(vehicle).__name__}: give a CollisionAvoidance of its own or None",
                )  # fmt: skip
            cbf_robot = team.robot_params()
            avoidance.check_reach(cbf_robot)
            avoidance = CBFSafetyFilter(avoidance, cbf_robot)
        return controller, transit, avoidance

    def _plan(
        self, tr: TrackerConfig, *, controller: Any, transit: Any, allocation: Any,
        avoidance: Any,
    ) -> StepPlan:
        """The parts as their declared interfaces and how each step computes them."""
        team = self.team
        vehicle = team.vehicle
        law = ControllerBase.of(controller)
        planner = TransitBase.of(transit)
        avoid_cfg = avoidance if isinstance(avoidance, AvoidanceConfig) else None
        layer = None if avoidance is None or avoid_cfg is not None else AvoidanceBase.of(avoidance)
        model = VehicleBase.of(vehicle)
        unicycle_cmds = tuple(model.input_names) == ("v", "w")
        builtin_controller = type(controller) in (TangentLinearController, DeLucaController)
        builtin_transit = type(transit) is StraightLineTransit
        builtin_vehicle = type(vehicle) is Unicycle
        for part, builtin in (
            (
                "controller",
                builtin_controller
                or isinstance(controller, BoundaryFeedforwardController | GuidingFieldController),
            ),
            ("transit", builtin_transit or isinstance(transit, HazardAwareTransit)),
            ("avoidance", avoid_cfg is not None),
        ):
            if builtin and not unicycle_cmds:
                raise InputError(
                    part,
                    f"the built-in {part} commands a unicycle (v, w); the vehicle "
                    f"{type(vehicle).__name__} takes {tuple(model.input_names)}: give a "
                    f"{part} of its own" + (" or None" if part == "avoidance" else ""),
                )
        self.controller, self.transit, self.avoidance = controller, transit, avoidance
        self.schedule = law.schedule  # (a built-in law's own; the others: the default)
        line = transit if isinstance(transit, StraightLineTransit) else None
        self.tracker = dataclasses.replace(
            tr,
            nonlinear=controller.nonlinear if isinstance(controller, TangentLinearController)
            else tr.nonlinear,
            transit_speed=tr.transit_speed if line is None else line.speed,
            heading_gain=tr.heading_gain if line is None else line.heading_gain,
            avoidance=avoid_cfg,
        )
        self.robot = team.robot_params() if builtin_vehicle else None
        if self.robot is None and unicycle_cmds:
            self.robot = Unicycle(v_max=team.v_max).robot(
                radius=team.radius, fov_radius=team.fov_radius
            )
        # --- allocation
        if allocation is None:  # (a planner's path lengths rank the robots when it has them)
            allocation = default_policy(travel=planner.allocation_distances())
        policy = AllocationBase.of(allocation)
        self.allocation = allocation
        # --- the plan of a step
        everyone = np.arange(team.size, dtype=np.int64)
        avoid_ok = avoidance is None or avoid_cfg is not None
        return StepPlan(
            vehicle=PartPlan("vehicle", vehicle, model, builtin_vehicle, everyone),
            controller=PartPlan("controller", controller, law, builtin_controller, everyone,
                                self._kernel_rows(law, builtin_controller)),
            transit=PartPlan("transit", transit, planner, builtin_transit, everyone),
            avoidance=None if avoidance is None else PartPlan(
                "avoidance", avoidance, layer, avoid_cfg is not None, everyone),
            allocation=PartPlan("allocation", allocation, policy, False, everyone),
            fused=builtin_controller and builtin_transit and builtin_vehicle and avoid_ok,
            compiled_without_transit=(builtin_controller and builtin_vehicle and avoid_ok
                                      and not builtin_transit),
            swaps=policy.exit_swaps,
            records=self._kernel_records(avoid_cfg),
            robot=self.robot,
            avoid_config=avoid_cfg,
            neighbour_grid=avoid_cfg is not None and team.size > 48,
            update_every=self.update_every,
            idle_every=self._idle_every,
            snapshot_every=max(1, round(self.snapshot_interval / self.dt)),
        )  # fmt: skip

    def _kernel_rows(self, law: ControllerBase, builtin: bool) -> NDArray[np.int64]:
        """The rows whose tracking commands the compiled navigation computes: all for the
        thesis's law, else the rows the law declares the thesis's (``thesis_rows``) whose
        unicycle saturates within the kernel's limits, in the same way."""
        if builtin:
            return np.arange(self.team.size, dtype=np.int64)
        rows = np.asarray(law.thesis_rows(self.schedule, nonlinear=self.tracker.nonlinear),
                          dtype=np.int64).reshape(-1)  # fmt: skip
        robot = self.robot if self.robot is not None else Unicycle().robot()
        models = self.team.vehicles
        keep = [
            int(i) for i in rows
            if 0 <= i < len(models) and isinstance(models[i], Unicycle)
            and models[i].v_max <= robot.v_max and models[i].w_max <= robot.w_max
            and models[i].saturation == robot.saturation
        ]  # fmt: skip
        return np.asarray(keep, dtype=np.int64)

    def _kernel_records(self, avoid_cfg: AvoidanceConfig | None) -> StepParams:
        robot = self.robot if self.robot is not None else Unicycle().robot()
        if avoid_cfg is not None:
            avoid_cfg.check_reach(robot)
        trk, sched = navigation_params(self.schedule, robot, self.tracker)
        cfg = AvoidanceConfig() if avoid_cfg is None else avoid_cfg
        return StepParams(
            trk=trk,
            sched=sched,
            avoid=avoid_params(robot, cfg),
            dt=self.dt,
            avoid_on=avoid_cfg is not None,
            pair_radius=pair_radius(robot, cfg, self.dt),
        )

    @classmethod
    def from_scenario(
        cls,
        scenario: Scenario,
        *,
        controller: Controller | PerimeterAwareController | None = None,
        transit: TransitPlanner | None = None,
        allocation: AllocationPolicy | None = None,
        avoidance: Any = _FROM_TRACKER,
        idleness: IdlenessConfig | None = _IDLENESS,
        spacing: SpacingConfig | None = None,
    ) -> World:
        """The world a validated scenario file describes (:func:`perimctl.load_scenario`).

        The parts given replace the scenario's (a ``transit`` planner with
        ``travel_distances`` also ranks the default allocation by its paths); the
        scenario's settings (``dt``, duration, tracker...) change with
        :meth:`perimctl.Scenario.with_overrides`.

        Raises
        ------
        ScenarioError
            For what depends on several parts of the file (one line naming file and key).
        """
        from .scenario.parts import FROM_SCENARIO, scenario_parts

        if not isinstance(scenario, Scenario):
            raise InputError("scenario", "must be a Scenario (perimctl.load_scenario)")
        parts = scenario_parts(
            scenario, controller=controller, transit=transit, allocation=allocation,
            avoidance=FROM_SCENARIO if avoidance is _FROM_TRACKER else avoidance,
            idleness=FROM_SCENARIO if idleness is _IDLENESS else idleness, spacing=spacing,
        )  # fmt: skip
        try:
            w = cls(parts.perimeters, parts.team, **parts.kwargs)
        except ScenarioError:
            raise
        except InputError as err:
            raise ScenarioError(scenario.source, err.field, err.problem) from None
        w.scenario = scenario
        return w

    # ------------------------------------------------------------------ the loop

    @property
    def perimeters(self) -> PerimeterSet:
        """The perimeter set every run starts from (a copy is stepped)."""
        return self._set0

    def reset(self) -> WorldState:
        """Start again from the initial state (same parts, same seed); returns the state."""
        self._engine = Engine(self, capacity=256)
        return self._engine.state()

    def _running(self) -> Engine:
        eng = self._engine
        if eng is None:
            eng = self._engine = Engine(self, capacity=256)
        return eng

    @property
    def config(self) -> TrackerConfig:
        """The tracker configuration with the parts' fields resolved (same as ``tracker``)."""
        return self.tracker

    @property
    def state(self) -> WorldState:
        """The current state (the initial one before the first :meth:`step`)."""
        return self._running().state()

    def step(self, *, poses: Any = None, commands: Any = None) -> WorldState:
        """Advance the world by one ``dt`` and return the new state.

        Parameters
        ----------
        poses : (R, 3) array_like, optional
            Measured poses at the current time, replacing the simulated ones before the
            commands are computed (an external simulator or a live robot drives the loop:
            it applies :attr:`WorldState.commands` and reports the poses it reached).
        commands : (R, 2) array_like, optional
            Commands of this step given from outside (a learned policy, a joystick): each
            finite row replaces the robot's command from the controller or the transit
            planner; a row of NaN keeps the parts' command. The vehicle's limits and the
            safety layer (collision avoidance, the regions a planner keeps out of) still
            apply to them, so :attr:`WorldState.commands` holds what was executed.

        Returns
        -------
        WorldState
            The state at ``t + dt``; its ``commands`` are the ones held during the step.

        Raises
        ------
        SimulationError
            If a pose, a command or a perimeter sample becomes NaN or infinite.
        InputError
            If ``poses`` is not an ``(R, 3)`` array of finite numbers (a string, a ragged
            list, ...).
        """
        eng = self._running()
        if poses is not None:
            if isinstance(poses, str | bytes):
                raise InputError("poses", f"must be an (R, 3) array of numbers, got {poses!r}")
            try:
                poses = np.asarray(poses, dtype=float)
            except (TypeError, ValueError):
                raise InputError(
                    "poses", "must be an (R, 3) array of numbers (rows [x, y, theta])"
                ) from None
            eng.set_poses(poses)
        if commands is not None:
            commands = _external_commands(commands, self.team.size)
        eng.advance(commands)
        return eng.state()

    def assign(self, robot: str | int, perimeter: str | None) -> WorldState:
        """Send a robot to a perimeter from the next step on (an operator's or a policy's call).

        The robot's reference restarts: it drives in transit to its entry point on
        ``perimeter`` (as after an exit-point swap, thesis Sec. 3.3.5) and tracks it from
        there. The allocation policy decides again at the next merge, split or exit point.

        Parameters
        ----------
        robot : str or int
            Robot name or team index.
        perimeter : str or None
            Name of a current perimeter; None parks the robot (idle).

        Returns
        -------
        WorldState
            The state with the new assignment (time does not advance).

        Raises
        ------
        InputError
            For an unknown robot or a perimeter that does not exist now.

        Examples
        --------
        >>> import perimctl as pc
        >>> world = pc.World.from_scenario(pc.load_scenario("transit_two_regions"))
        >>> world.state.assignment
        ('far', 'a', 'b')
        >>> world.assign("red", "a").assignment
        ('a', 'a', 'b')
        """
        return self.assign_many({robot: perimeter})

    def assign_many(self, assignments: Mapping[str | int, str | None]) -> WorldState:
        """:meth:`assign` for several robots at once: ``{robot: perimeter or None}``.

        Examples
        --------
        >>> import perimctl as pc
        >>> world = pc.World.from_scenario(pc.load_scenario("transit_two_regions"))
        >>> world.assign_many({"red": "a", 2: None}).assignment
        ('a', 'a', None)
        """
        if not isinstance(assignments, Mapping):
            raise InputError("assignments", "must be a mapping {robot: perimeter or None}")
        eng = self._running()
        todo = [(self._robot_index(r), p) for r, p in assignments.items()]
        for _, perimeter in todo:
            if perimeter is not None and perimeter not in eng.pset.perimeters:
                now = ", ".join(eng.pset.perimeters) or "none"
                raise InputError(
                    "perimeter", f"no perimeter {perimeter!r} now (perimeters: {now})"
                )
        for i, perimeter in todo:
            eng.reassign(i, perimeter)
        return eng.state()

    def _robot_index(self, robot: Any) -> int:
        """The team index of a robot given by name or index (InputError otherwise)."""
        names = self.team.names
        if isinstance(robot, str):
            if robot not in names:
                raise InputError("robot", f"no robot named {robot!r} (robots: {', '.join(names)})")
            return names.index(robot)
        if isinstance(robot, int | np.integer) and not isinstance(robot, bool):
            if not 0 <= int(robot) < len(names):
                raise InputError("robot", f"index {robot} is not in 0..{len(names) - 1}")
            return int(robot)
        raise InputError("robot", f"must be a robot name or team index, got {robot!r}")

    def exposed(self) -> NDArray[np.bool_]:
        """Whether each robot's footprint overlapped a region other than its own target at
        the start of the last step (the flags of :attr:`SimulationResult.hazard`; all
        False before the first step).

        Examples
        --------
        >>> import perimctl as pc
        >>> world = pc.World.from_scenario(pc.load_scenario("transit_two_regions"))
        >>> s = world.step()
        >>> world.exposed().tolist()
        [False, False, False]
        """
        eng = self._running()
        if eng.k == 0:
            return np.zeros(self.team.size, dtype=bool)
        eng._record_hazard(eng.k - 1)
        return eng.hazard.flags[eng.k - 1].copy()

    def boundary_idleness(self) -> dict[str, NDArray[np.float64]]:
        """Idleness now (s) of the measured boundary points of every current perimeter.

        The points are those of :class:`IdlenessConfig` (``points`` per perimeter, equally
        spaced in the curve parameter from parameter 0); a point's idleness is the time
        since a robot last saw it, up to the present (observations are made as
        ``idleness.interval`` says). Empty when idleness is not measured.

        Examples
        --------
        >>> import perimctl as pc
        >>> world = pc.World.from_scenario(pc.load_scenario("single_circle"))
        >>> for _ in range(40):
        ...     s = world.step()
        >>> idle = world.boundary_idleness()["circle"]
        >>> idle.shape, float(idle.max())
        ((64,), 2.0)
        """
        eng = self._running()
        if eng.idle is None:
            return {}
        return eng.idle.idleness(eng.k * self.dt, eng.pset.perimeters)

    def boundary_idleness_array(self) -> tuple[tuple[str, ...], NDArray[np.float64]]:
        """:meth:`boundary_idleness` as the perimeters' names and one ``(P, M)`` array.

        Row ``j`` holds the idleness of ``names[j]``'s points (the same values, without a
        dictionary of rows: what a learning environment reads at every step). ``((), an
        empty (0, 0) array)`` when idleness is not measured.

        Examples
        --------
        >>> import perimctl as pc
        >>> world = pc.World.from_scenario(pc.load_scenario("single_circle"))
        >>> for _ in range(40):
        ...     s = world.step()
        >>> names, idle = world.boundary_idleness_array()
        >>> names, idle.shape, float(idle.max())
        (('circle',), (1, 64), 2.0)
        """
        eng = self._running()
        if eng.idle is None:
            return (), np.zeros((0, 0))
        return eng.idle.idleness_array(eng.k * self.dt, eng.pset.perimeters)

    def result(self) -> SimulationResult:
        """The log of the run so far (every step since the last :meth:`reset`)."""
        return self._running().result()

    def run(
        self, *, duration: float | None = None, progress: ProgressCallback | None = None
    ) -> SimulationResult:
        """Simulate from the initial state (fresh state every call; same seed, same result).

        Parameters
        ----------
        duration : float, optional
            Simulated time in s (default: the world's ``duration``).
        progress : callable(done, total), optional
            Called every few steps with the number of steps done.

        Returns
        -------
        SimulationResult

        Raises
        ------
        SimulationError
            If a pose, a command or a perimeter sample becomes NaN or infinite.
        """
        d = self.duration if duration is None else _duration(duration, self.dt)
        n_steps = max(1, round(d / self.dt))
        eng = self._engine = Engine(self, capacity=n_steps + 1)
        report_every = max(1, n_steps // 200)
        for k in range(n_steps):
            eng.advance()
            if progress is not None and (k + 1) % report_every == 0:
                progress(k + 1, n_steps)
        res = eng.result()
        if progress is not None:
            progress(n_steps, n_steps)
        return res


def _external_commands(commands: Any, n: int) -> NDArray[np.float64]:
    """``commands`` of :meth:`World.step` as an ``(n, 2)`` array (NaN rows: the parts')."""
    if isinstance(commands, str | bytes):
        raise InputError("commands", f"must be an ({n}, 2) array of numbers, got {commands!r}")
    try:
        c = np.array(commands, dtype=float)
    except (TypeError, ValueError):
        raise InputError("commands", f"must be an ({n}, 2) array of numbers") from None
    if c.shape != (n, 2):
        raise InputError("commands", f"must have shape ({n}, 2), got {c.shape}")
    if np.isinf(c).any():
        raise InputError("commands", "contain infinite values (NaN rows keep the parts' command)")
    return c


def _model_parts(team: Team, tr: TrackerConfig, *, controller: Any, transit: Any,
                 avoidance: Any) -> tuple[Any, Any, Any]:  # fmt: skip
    """Default controller, transit and avoidance of a team of built-in non-unicycle models.

    A :class:`HazardAwareTransit` planner is wrapped in a
    :class:`~perimctl.navigation.fleet.HazardAwareFleetTransit` (each robot follows its
    paths with the law of its kind). ``avoidance``: an :class:`AvoidanceConfig` (its
    ``margin`` is kept, around every robot's own footprint), a user's layer (kept) or None.
    """
    from ..navigation.fleet import (
        Fleet,
        FleetController,
        FleetTransit,
        FootprintAvoidance,
        HazardAwareFleetTransit,
    )

    vehicle = team.vehicle
    fleet = vehicle if isinstance(vehicle, Fleet) else Fleet.uniform(vehicle, team.size)
    if controller is None:
        controller = FleetController(fleet, nonlinear=tr.nonlinear)
    elif isinstance(controller, TangentLinearController) and isinstance(vehicle, Fleet):
        controller = FleetController(fleet, schedule=controller.schedule,
                                     nonlinear=controller.nonlinear)  # fmt: skip
    if transit is None:
        transit = FleetTransit(fleet, speed=tr.transit_speed, heading_gain=tr.heading_gain)
    elif isinstance(transit, HazardAwareTransit):  # its paths, followed by each robot's own law
        transit = HazardAwareFleetTransit(fleet, transit)
    if isinstance(avoidance, AvoidanceConfig):
        avoidance = FootprintAvoidance(
            tuple(float(r) for r in team.footprints), fleet.kinds, margin=avoidance.margin,
            vehicles=fleet,
        )  # fmt: skip
    return controller, transit, avoidance


def _start(pset: PerimeterSet, team: Team, policy: Any, *, swaps: bool) -> WorldStart:
    """The start of every run: allocation, exit points and curve tables (computed once)."""
    from ..perimeter.fasteval import SplineTables

    pers = list(pset.perimeters.values())
    allocation = policy.allocate(
        np.array(team.poses[:, :2]), pers, robot_ids=team.names, v_max=team.allocation_speeds()
    )
    tables = SplineTables()
    tables.batch(pers)
    pset._prepare_refit()  # (the first update's refit pack, shared by every run)
    return WorldStart(pset, allocation, _exit_table(pers) if swaps else None, tables)


def _idleness_setting(value: Any, dt: float, update_every: int) -> tuple[Any, int]:
    """The idleness configuration and its observation period in steps."""
    if value is None:
        return None, 0
    if not isinstance(value, IdlenessConfig):
        raise InputError("idleness", "must be an IdlenessConfig or None")
    if value.interval is None:  # every perimeter update, at most once a simulated second
        return value, update_every * max(1, math.ceil(1.0 / (dt * update_every) - 1e-9))
    every = round(value.interval / dt)
    if every < 1 or abs(every * dt - value.interval) > 1e-9 * max(1.0, value.interval):
        raise InputError(
            "idleness.interval", f"{value.interval:g} s must be a whole number (>= 1) of steps"
        )
    return value, int(every)


def _duration(value: Any, dt: float) -> float:
    d = _positive("duration", value)
    if d < dt:
        raise InputError("duration", f"{d:g} s is shorter than dt")
    return d

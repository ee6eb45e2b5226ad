"""A scenario is data: one diagram of vehicle loops, how long to simulate it, and how to analyse the logs.

::

    ch2_hover_constant_wind:            # a name in a scenarios/*.yaml file
      description: ...
      thesis: "2.5.1"
      duration_s: 10.0
      random_seed: 0
      log_period_s: 0.008
      vehicles:                         # one loop each, all in one diagram
        compensated: {...}              # a VehicleLoopConfig
        uncompensated: {<<: *ch2_loop, controller: !NearHover {compensate: false}}
      analysis: !NearHoverAnalysis {disturbance_start_s: 2.0}

:func:`BuildScenario` makes the :class:`~pydrake.systems.framework.Diagram`; :func:`Simulate` runs it with
Drake's ``Simulator`` and returns the logs; the analysis turns logs into metrics and figures
(``drake_hri.analysis``).
"""

from __future__ import annotations

import dataclasses
import math
import signal
import sys
import time
import typing

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator, SimulatorConfig
from pydrake.systems.framework import DiagramBuilder

from drake_hri.analysis import AnalysisSpec, TimeSeries
from drake_hri.station.config import VehicleLoopConfig
from drake_hri.station.loop import AddVehicleLoop, VehicleLoop
from drake_hri.validation import is_seed


def default_simulator_config(max_step_s: float = 1e-3, accuracy: float = 1e-8) -> SimulatorConfig:
    """RK3 with error control, steps of at most ``max_step_s``, as fast as the hardware allows."""
    return SimulatorConfig(integration_scheme="runge_kutta3", max_step_size=max_step_s, accuracy=accuracy,
                           use_error_control=True, target_realtime_rate=0.0, publish_every_time_step=False)


#: Relative headroom added to the integrator's maximum step (:func:`apply_simulator_config`).
MAX_STEP_HEADROOM = 1e-6


def apply_simulator_config(config: SimulatorConfig, simulator: Simulator) -> None:
    """Drake's ``ApplySimulatorConfig``, with the maximum step raised by a relative ``MAX_STEP_HEADROOM``
    under error control.

    Drake's periodic event times are ``k * period``; the interval from one to the next is the period only
    to within rounding (``1001 * 0.001 - 1.0`` exceeds ``0.001`` by 1.1e-16). With ``max_step_size`` equal
    to the period, the error-controlled stepper caps the step at the maximum and then takes a sliver step
    of ~1e-16 s to the event: a whole extra step (its three derivative evaluations) at every other tick of
    a 1 kHz loop after t = 1 s. The headroom lets the step reach the event instead; the steps taken are
    the event intervals, as intended, and the maximum is exceeded by at most a millionth.
    """
    ApplySimulatorConfig(config, simulator)
    if config.use_error_control:
        simulator.get_mutable_integrator().set_maximum_step_size(config.max_step_size * (1.0 + MAX_STEP_HEADROOM))


@dataclasses.dataclass
class Scenario:
    """One experiment (see the module docstring).

    Args:
        description: what it shows, in a sentence or two.
        thesis: the thesis section it reproduces ("" for experiments beyond the thesis).
        duration_s: simulated time [s], finite and > 0.
        random_seed: added to every noise and gust seed (same seed, bit-identical run).
        log_period_s: sampling period of the logs [s]; ``log_periods_s`` overrides it per signal name
            (e.g. ``{wrench_cmd: 0.001}`` to log the commands at every controller tick); the signals in
            ``fast_logs`` are logged a second time every ``fast_log_period_s``, as ``<signal>_fast``.
        simulator_config: Drake's SimulatorConfig.
        vehicles: the loops, by name (the name prefixes their systems, logs and metrics).
        analysis: what to compute from the logs (``drake_hri.analysis``); none gives no metrics.
    """

    description: str = ""
    thesis: str = ""
    duration_s: float = 10.0
    random_seed: int = 0
    log_period_s: float = 0.01
    log_periods_s: typing.Dict[str, float] = dataclasses.field(default_factory=dict)
    fast_logs: typing.List[str] = dataclasses.field(default_factory=list)
    fast_log_period_s: float = 1e-3
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=default_simulator_config)
    vehicles: typing.Dict[str, VehicleLoopConfig] = dataclasses.field(default_factory=dict)
    analysis: typing.Optional[AnalysisSpec] = None


@dataclasses.dataclass
class ScenarioHandles:
    """What :func:`BuildScenario` returns beside the diagram: each loop's handles, by vehicle name."""

    loops: typing.Dict[str, VehicleLoop]

    def initialize(self, root_context) -> None:
        """Puts every vehicle at its initial state."""
        for loop in self.loops.values():
            loop.set_initial_state(root_context)


def BuildScenario(scenario: Scenario, meshcat=None):
    """``(diagram, ScenarioHandles)`` of ``scenario``: every vehicle loop in one diagram (None without vehicles),
    less the loops' optional systems that nothing in it reads (their ports in the handles' ``signals`` are then
    not the diagram's)."""
    builder = DiagramBuilder()
    loops = {}
    for name, loop_config in scenario.vehicles.items():
        try:
            loops[name] = AddVehicleLoop(builder, loop_config, name=name, meshcat=meshcat,
                                         log_period_s=scenario.log_period_s, log_periods_s=scenario.log_periods_s,
                                         fast_logs=scenario.fast_logs, fast_log_period_s=scenario.fast_log_period_s,
                                         random_seed=scenario.random_seed, duration_s=scenario.duration_s)
        except ValueError as e:
            raise ValueError(f"vehicles.{name}.{e}" if not str(e).startswith("vehicles.") else str(e)) from None
    if not loops:  # a design study (no vehicles): nothing to simulate
        return None, ScenarioHandles(loops=loops)
    remove_unread(builder, [system for loop in loops.values() for system in loop.optional_systems])
    diagram = builder.Build()
    diagram.set_name("scenario")
    return diagram, ScenarioHandles(loops=loops)


def remove_unread(builder, systems) -> None:
    """Removes from ``builder`` each of ``systems`` whose outputs nothing reads, until none is left (a removed
    truth Adder leaves its sources unread). Every leaf system costs time at every integrator stage whatever it
    computes (Drake pushes each stage's time into every leaf's context; benchmarks/README.md measures it): a
    closed scenario diagram does not pay for the loops' :attr:`~drake_hri.station.VehicleLoop.optional_systems`,
    which stay usable as Python objects (the logs' truth and saturation flags are derived by them after the
    run)."""
    pending = list(systems)
    while True:
        read = {system.get_name() for system, _ in builder.connection_map().values()}
        unread = [system for system in pending if system.get_name() not in read]
        if not unread:
            return
        for system in unread:
            builder.RemoveSystem(system)
            pending.remove(system)


@dataclasses.dataclass
class SimulationResult:
    """The logs of a run and how it went.

    Attributes:
        logs: ``<vehicle>/<signal>`` -> :class:`~drake_hri.analysis.TimeSeries`.
        simulated_s: simulated time reached [s]; ``wall_time_s``: how long it took [s]; ``cpu_time_s``: the
            process CPU time it took [s] (steadier than wall time on a shared machine).
        partial: True if the run stopped before ``duration_s`` (interrupted or failed).
        interrupted: True if SIGINT or SIGTERM stopped it.
        error: the failure's message, or "".
        steps, derivative_evaluations: what the error-controlled integrator did (its steps taken and its
            evaluations of the diagram's time derivatives; each step ends at the latest at the next event,
            a controller tick): where a slow run's time goes besides the per-tick work.
    """

    logs: typing.Dict[str, TimeSeries]
    simulated_s: float
    wall_time_s: float
    partial: bool = False
    error: str = ""
    interrupted: bool = False
    cpu_time_s: float = math.nan
    steps: int = 0
    derivative_evaluations: int = 0

    @property
    def real_time_factor(self) -> float:
        return self.simulated_s / max(self.wall_time_s, 1e-9)

    @property
    def real_time_factor_cpu(self) -> float:
        return self.simulated_s / max(self.cpu_time_s, 1e-9)


def Simulate(scenario: Scenario, diagram, handles: ScenarioHandles, *, progress: typing.Optional[bool] = None,
             label: str = "") -> SimulationResult:
    """Runs ``diagram`` for ``scenario.duration_s`` and collects every loop's logs.

    A progress bar follows the simulator's time through ``Simulator.set_monitor``, so how the run is watched
    never changes what it computes (``AdvanceTo`` is called once, for the whole duration): tqdm in a terminal
    or notebook by default, one line per 10 % on stderr otherwise, none with ``progress=False``. SIGINT and
    SIGTERM (in the main thread) make the monitor end the run after the current step and keep what was
    simulated (``partial``, ``error = "interrupted by SIGINT"``; a second signal abandons the run with
    KeyboardInterrupt); an exception raised inside a system (a NaN refused by a controller, a solver failure)
    ends it too, ``error`` then holds its type and message. The context's random state comes from
    ``SetRandomContext`` with ``RandomGenerator(random_seed)``, then each loop's initial state and noise seeds
    (:meth:`VehicleLoop.set_initial_state`): the same seed gives a bit-identical run.
    """
    from pydrake.systems.framework import EventStatus
    simulator = Simulator(diagram)
    apply_simulator_config(scenario.simulator_config, simulator)
    context = simulator.get_mutable_context()
    if not is_seed(scenario.random_seed):
        raise ValueError(f"random_seed = {scenario.random_seed!r}: must be an integer in [0, 2**32 - 1]")
    diagram.SetRandomContext(context, RandomGenerator(int(scenario.random_seed)))
    handles.initialize(context)
    visualizers = [loop.systems["visualizer"] for loop in handles.loops.values() if "visualizer" in loop.systems]
    for vis in visualizers:
        vis.StartRecording(False)
    duration = scenario.duration_s
    bar = _progress_bar(progress, duration, label)
    stop = {"signal": None}

    def monitor(root_context):
        if bar is not None:
            bar.update(root_context.get_time())
        if stop["signal"] is not None:
            return EventStatus.ReachedTermination(diagram, f"interrupted by {signal.Signals(stop['signal']).name}")
        return EventStatus.DidNothing()

    if bar is not None:
        simulator.set_monitor(monitor)
    # Without a bar the monitor (a Python call after every step) is installed only once a signal arrives.
    previous = _install_signal_handlers(stop, lambda: simulator.set_monitor(monitor))
    error = ""
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        simulator.Initialize()
        simulator.AdvanceTo(duration)
    except Exception as e:  # noqa: BLE001 - any failure inside a system ends the run with its logs kept
        error = f"{type(e).__name__}: {e}"
    finally:
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        _restore_signal_handlers(previous)
        if bar is not None:
            bar.close()
    for vis in visualizers:
        vis.StopRecording()
        vis.PublishRecording()
    simulated = context.get_time()
    logs = {}
    for name, loop in handles.loops.items():
        for signal_name, spec in loop.logs.items():
            logs[f"{name}/{signal_name}"] = spec.read(context)
    if stop["signal"] is not None and not error:
        error = f"interrupted by {signal.Signals(stop['signal']).name}"
    integrator = simulator.get_integrator()
    return SimulationResult(logs=logs, simulated_s=simulated, wall_time_s=wall, cpu_time_s=cpu,
                            partial=bool(error or simulated < duration), error=error,
                            interrupted=stop["signal"] is not None, steps=integrator.get_num_steps_taken(),
                            derivative_evaluations=integrator.get_num_derivative_evaluations())


def _install_signal_handlers(stop, on_signal):
    """SIGINT/SIGTERM set ``stop["signal"]`` and call ``on_signal()`` (which installs the monitor that ends the
    run after the current step); a second one, if the run does not reach its next step, raises
    KeyboardInterrupt (the run is abandoned)."""
    def handler(signum, frame):
        if stop["signal"] is not None:
            raise KeyboardInterrupt
        stop["signal"] = signum
        on_signal()
    previous = {}
    try:
        for s in (signal.SIGINT, signal.SIGTERM):
            previous[s] = signal.signal(s, handler)
    except ValueError:  # not the main thread: leave the handlers alone
        pass
    return previous


def _restore_signal_handlers(previous):
    for s, h in previous.items():
        signal.signal(s, h)


class _Bar:
    """Progress in simulated seconds: tqdm in a terminal or notebook, else one line per 10 %."""

    def __init__(self, duration: float, label: str, interactive: bool):
        self._duration = duration
        self._label = label or "simulating"
        self._next = 0.1
        self._tqdm = None
        self._last = 0.0
        if interactive:
            from tqdm import tqdm
            self._tqdm = tqdm(total=duration, desc=self._label, unit="sim s", leave=False,
                              bar_format="{l_bar}{bar}| {n:.1f}/{total:.1f} sim s [{elapsed}<{remaining}]")

    def update(self, t: float) -> None:
        if self._tqdm is not None:
            if t - self._last >= 0.01 * self._duration or t >= self._duration:
                self._tqdm.update(t - self._last)
                self._last = t
            return
        while t >= self._next * self._duration - 1e-12 and self._next <= 1.0 + 1e-9:
            print(f"{self._label}: {self._next * 100:.0f} % ({t:.1f} / {self._duration:.1f} s simulated)",
                  file=sys.stderr, flush=True)
            self._next += 0.1

    def close(self) -> None:
        if self._tqdm is not None:
            self._tqdm.close()


def _progress_bar(progress, duration, label):
    if progress is False:
        return None
    interactive = sys.stderr.isatty() or "ipykernel" in sys.modules
    return _Bar(duration, label, interactive)

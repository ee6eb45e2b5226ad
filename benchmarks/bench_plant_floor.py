#!/usr/bin/env python3
"""The plant's own floor under a scenario: what one derivative evaluation of its plant and propellers costs
with no Python at all, and what the closed loop's evaluations would cost at that price.

    python benchmarks/bench_plant_floor.py [SCENARIO] [--vehicle NAME] [--repeats K]

The scenario (default ``ch3_push_hover``) runs closed loop once, logging its rotor commands and its true
disturbance and human wrenches at every 8 ms or 1 ms controller tick. Those drive the vehicle's plant and
propellers alone (``AddMultirotor`` without SceneGraph), open loop, through Drake's ``TrajectorySource``s
(the commands held, the wrench ``[tau_W; f_W]`` interpolated), at the scenario's integrator settings::

    TrajectorySource (u, zero-order hold) ──► Propeller ──► MultibodyPlant
    TrajectorySource ([tau_W; f_W], first-order hold) ──────► generalized force

Open loop the vehicle leaves the closed loop's path (it is not stabilised), so the replay's step count is
not the scenario's; what it measures is the CPU time per derivative evaluation. Multiplied by the closed
loop's own evaluation count, that is the part of the scenario's C++ time (``profile.py``'s ceiling) the plant
and the integrator take; the rest is the loop's other systems, their events and its logs. Numbers are
printed, not asserted.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from _cli import check_scenarios, positive_int
from drake_hri import scenarios
from drake_hri.plant import AddMultirotor
from drake_hri.station import BuildScenario, Simulate
from drake_hri.station.scenario import apply_simulator_config


def _generalized_wrench(logs, vehicle, x) -> np.ndarray:
    """``[tau_W; f_W]`` (k, 6) of the logged truths ``[f_W; tau_B]`` at the logged states ``x`` (k, 12)."""
    out = np.zeros((len(x.t), 6))
    for signal in ("disturbance_true", "human_true"):
        truth = logs.get(f"{vehicle}/{signal}")
        if truth is None:
            continue
        for k, (rpy, w) in enumerate(zip(x.values[:, 3:6], truth.values)):
            out[k, :3] += RollPitchYaw(rpy).ToRotationMatrix().multiply(w[3:6])
            out[k, 3:] += w[:3]
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", default="ch3_push_hover")
    parser.add_argument("--vehicle", help="the vehicle to replay (default: the scenario's first)")
    parser.add_argument("--repeats", type=positive_int, default=3, help="replays (the fastest is reported)")
    args = parser.parse_args()
    check_scenarios(parser, [args.scenario])
    scenario = scenarios.load_checked(args.scenario)
    if not scenario.vehicles:
        parser.error(f"{args.scenario}: a design study, it has no vehicle to replay")
    vehicle = args.vehicle or next(iter(scenario.vehicles))
    if vehicle not in scenario.vehicles:
        parser.error(f"--vehicle {vehicle}: {args.scenario} has {', '.join(scenario.vehicles)}")

    tick_s = scenario.simulator_config.max_step_size  # the loops' controller period in the catalogue
    present = BuildScenario(scenario)[1].loops[vehicle].signals
    logged = ", ".join(f"{signal}: {tick_s!r}" for signal in ("rotor_command", "x", "disturbance_true", "human_true")
                       if signal in present)
    scenario = scenarios.load_checked(args.scenario, f"{{log_periods_s: {{{logged}}}}}")
    diagram, handles = BuildScenario(scenario)
    run = Simulate(scenario, diagram, handles, progress=False)
    closed = run.derivative_evaluations
    print(f"{args.scenario} closed loop: {run.real_time_factor_cpu:.1f}x real time, {run.steps} steps, "
          f"{closed} derivative evaluations")

    u, x = run.logs[f"{vehicle}/rotor_command"], run.logs[f"{vehicle}/x"]
    builder = DiagramBuilder()
    plant = AddMultirotor(builder, handles.loops[vehicle].params, num_external_force_inputs=0, visual=False)
    commands = builder.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(u.t, u.values.T)))
    wrench = builder.AddSystem(TrajectorySource(
        PiecewisePolynomial.FirstOrderHold(x.t, _generalized_wrench(run.logs, vehicle, x).T)))
    builder.Connect(commands.get_output_port(), plant.rotor_command_input)
    builder.Connect(wrench.get_output_port(), plant.generalized_force_input)
    replay = builder.Build()

    best = None
    for _ in range(args.repeats):
        simulator = Simulator(replay)
        apply_simulator_config(scenario.simulator_config, simulator)
        plant.set_thesis_state(simulator.get_mutable_context(), x.values[0])
        simulator.Initialize()
        start = time.process_time()
        simulator.AdvanceTo(scenario.duration_s)
        cpu = time.process_time() - start
        integrator = simulator.get_integrator()
        run = (cpu / integrator.get_num_derivative_evaluations(), cpu, integrator.get_num_derivative_evaluations(),
               integrator.get_num_steps_taken())
        best = run if best is None or run < best else best
    per_evaluation, cpu, evaluations, replay_steps = best
    floor_s = closed * per_evaluation
    print(f"replay (plant and propellers, open loop): {replay_steps} steps, {evaluations} derivative evaluations "
          f"in {cpu:.3f} s of CPU, {per_evaluation * 1e6:.2f} us each")
    print(f"the closed loop's evaluations at that price: {floor_s:.3f} s of CPU, "
          f"{scenario.duration_s / floor_s:.0f}x real time with nothing else in the loop")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""Open-loop hover (foundation, thesis sec 2.2 and 5.3): the table-5.2 hexarotor and the table-2.1 quadrotor
each fly their exact least-effort hover command ``u_hover`` (``Jbar u_hover = [0, 0, m g, 0, 0, 0]``) from rest
at 1 m; how far they drift measures the plant, the allocation and the integrator together.

Built plainly from the plant and Drake primitives, one branch per vehicle::

    ConstantVectorSource(u_hover) ──u──► AddMultirotor (plant + Propellers + state adapter) ──x──► log

Writes metrics.json (``max_position_drift_m_<vehicle>``, ``max_attitude_drift_rad_<vehicle>``), hover_drift.png,
diagram.dot and diagram.svg into --out.

    diagrams/hover.py [--out DIR] [--duration S]
"""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, LogVectorOutput

from _script import parse_args, write_diagram, write_report
from drake_hri.analysis.hover import rotation_angle_between
from drake_hri.geometry import hover_command
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, RPY, STATE_SIZE
from drake_hri.scenarios import ScenarioResult
from drake_hri.station.scenario import apply_simulator_config, default_simulator_config
from drake_hri.viz import figure, plot_series

VEHICLES = {"hexarotor": (MultirotorParams.thesis_table_5_2(), [0.0, 0.0, 1.0]),
            "quadrotor": (MultirotorParams.thesis_table_2_1(), [0.0, 1.5, 1.0])}


def main():
    args = parse_args(__doc__, "hover")
    duration_s = args.duration or 10.0

    builder = DiagramBuilder()
    vehicles, logs = {}, {}
    for name, (params, _) in VEHICLES.items():
        vehicle = AddMultirotor(builder, params, num_external_force_inputs=0, name=name)
        u_hover = builder.AddNamedSystem(f"{name}/u_hover", ConstantVectorSource(hover_command(params)))
        builder.Connect(u_hover.get_output_port(), vehicle.rotor_command_input)
        vehicles[name] = vehicle
        logs[name] = LogVectorOutput(vehicle.state_output, builder, 0.01)
    diagram = builder.Build()
    diagram.set_name("hover")
    write_diagram(diagram, args.out)

    simulator = Simulator(diagram)
    apply_simulator_config(default_simulator_config(), simulator)
    context = simulator.get_mutable_context()
    x0 = {}
    for name, (_, position) in VEHICLES.items():
        x0[name] = np.zeros(STATE_SIZE)
        x0[name][P_W] = position
        vehicles[name].set_thesis_state(context, x0[name])
    simulator.AdvanceTo(duration_s)

    metrics = {}
    fig, axes = figure(2, 1, title="Open-loop hover under u_hover")
    for name, sink in logs.items():
        log = sink.FindLog(context)
        t, x = log.sample_times(), log.data().T
        drift = np.linalg.norm(x[:, P_W] - x0[name][P_W], axis=1)
        angle = rotation_angle_between(np.tile(x0[name][RPY], (len(t), 1)), x[:, RPY])
        metrics[f"max_position_drift_m_{name}"] = float(drift.max())
        metrics[f"max_attitude_drift_rad_{name}"] = float(angle.max())
        plot_series(axes[0, 0], t, drift, labels=[name], ylabel="|p - p0| [m]")
        plot_series(axes[1, 0], t, angle, labels=[name], ylabel="attitude drift [rad]")
    write_report(ScenarioResult(name="hover", metrics=metrics, logs={}, figures={"hover_drift": fig},
                                simulated_s=context.get_time()), args.out)


if __name__ == "__main__":
    main()

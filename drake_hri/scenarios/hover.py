"""Scenario ``hover``: the table-5.2 hexarotor and the table-2.1 quadrotor under their exact hover command.

Open loop: each vehicle gets the constant least-effort ``u_hover`` with ``Jbar u_hover = [0,0,m g,0,0,0]``
(geometry.hover_command). With exact allocation and integration nothing should move; the drift measures
the plant, the allocation and the integrator together.

Metrics: ``max_position_drift_m_<kind>``, ``max_attitude_drift_rad_<kind>`` (kind: hexarotor, quadrotor;
max over the run of |p - p0| and of the rotation angle between R and R0) and ``real_time_factor``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_hri.geometry import hover_command
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor, P_W, RPY, STATE_SIZE
from drake_hri.scenarios import (Builder, ScenarioResult, collect_logs, default_simulator_config, log_port,
                                 simulate)
from drake_hri.viz import AddMeshcatVisualizer, figure, plot_series

STATE_LABELS = ("x", "y", "z", "roll", "pitch", "yaw", "xdot", "ydot", "zdot", "p", "q", "r")


@dataclasses.dataclass
class HoverConfig:
    """Settings of the ``hover`` scenario.

    Args:
        duration_s: simulated time [s].
        hexarotor_preset, quadrotor_preset: MultirotorParams preset names.
        altitude_m: initial (and commanded) height [m].
        spacing_m: the quadrotor starts this far along +y from the hexarotor (for the Meshcat view) [m].
        log_period_s: sampling period of the logs [s].
        simulator_config: Drake SimulatorConfig.
    """

    duration_s: float = 10.0
    hexarotor_preset: str = "thesis_table_5_2"
    quadrotor_preset: str = "thesis_table_2_1"
    altitude_m: float = 1.0
    spacing_m: float = 1.5
    log_period_s: float = 0.01
    simulator_config: SimulatorConfig = dataclasses.field(default_factory=default_simulator_config)


def rotation_angle_between(rpy_a: np.ndarray, rpy_b: np.ndarray) -> np.ndarray:
    """Angle [rad] of R_a^T R_b for rows of roll-pitch-yaw (ZYX) angles."""
    out = np.empty(len(rpy_a))
    for k, (a, b) in enumerate(zip(rpy_a, rpy_b)):
        R = RollPitchYaw(a).ToRotationMatrix().inverse() @ RollPitchYaw(b).ToRotationMatrix()
        out[k] = R.ToAngleAxis().angle()
    return out


def run_hover(config: HoverConfig, meshcat=None) -> ScenarioResult:
    builder = DiagramBuilder()
    vehicles = {"hexarotor": MultirotorParams.preset(config.hexarotor_preset),
                "quadrotor": MultirotorParams.preset(config.quadrotor_preset)}
    handles, specs, x0 = {}, {}, {}
    visualizers = []
    for k, (kind, params) in enumerate(vehicles.items()):
        m = AddMultirotor(builder, params, num_external_force_inputs=0, name=kind)
        u = builder.AddNamedSystem(f"{kind}_u_hover", ConstantVectorSource(hover_command(params)))
        builder.Connect(u.get_output_port(), m.rotor_command_input)
        specs[f"x_{kind}"] = log_port(builder, m.state_output, labels=STATE_LABELS, unit="SI",
                                      period_s=config.log_period_s)
        if meshcat is not None:
            visualizers.append(AddMeshcatVisualizer(builder, m.scene_graph, meshcat, prefix=kind))
        x0[kind] = np.zeros(STATE_SIZE)
        x0[kind][P_W] = [0.0, k * config.spacing_m, config.altitude_m]
        handles[kind] = m
    diagram = builder.Build()

    def initialize(context):
        for kind, m in handles.items():
            m.set_thesis_state(context, x0[kind])

    sim = simulate(diagram, duration_s=config.duration_s, simulator_config=config.simulator_config,
                   initialize=initialize, visualizers=visualizers, label="hover")
    logs = collect_logs(specs, sim.simulator.get_context())
    metrics = {"real_time_factor": sim.real_time_factor}
    fig, axes = figure(2, 1, title="Open-loop hover under u_hover")
    for kind in vehicles:
        x = logs[f"x_{kind}"].values
        drift = np.linalg.norm(x[:, P_W] - x0[kind][P_W], axis=1)
        angle = rotation_angle_between(np.tile(x0[kind][RPY], (len(x), 1)), x[:, RPY])
        metrics[f"max_position_drift_m_{kind}"] = float(drift.max())
        metrics[f"max_attitude_drift_rad_{kind}"] = float(angle.max())
        t = logs[f"x_{kind}"].t
        plot_series(axes[0, 0], t, drift, labels=[kind], ylabel="|p - p0| [m]",
                    colors=("tab:blue" if kind == "hexarotor" else "tab:orange",))
        plot_series(axes[1, 0], t, angle, labels=[kind], ylabel="attitude drift [rad]",
                    colors=("tab:blue" if kind == "hexarotor" else "tab:orange",))
    return ScenarioResult(name="hover", metrics=metrics, logs=logs, figures={"hover_drift": fig})


BUILDERS = {"hover": Builder(HoverConfig, run_hover,
                             "Open-loop hover of the table-5.2 hexarotor and table-2.1 quadrotor")}

#!/usr/bin/env python3
"""Chapter 3 (thesis sec 3.8.1, Fig. 3.3): a person pushes the sensor ring of the hovering table-3.1 quadrotor,
first steadily at s2 (45 deg, 1-3 s), then with a sudden impact at s5 (180 deg, at 8 s); the admittance (S = 0)
lets the vehicle give way and stay where it was pushed.

The loop is written here in Python as a ``VehicleLoopConfig`` (the same parts as scenarios/ch3.yaml) and
wired by ``AddVehicleLoop``::

    reference ──► Admittance (3.21) ──► GeometricController (3.22)-(3.27) ──► RotorAllocation ──► multirotor
                      ▲ F_a                 ▲ x_meas  ▲ wrench_dis_B           │ produced wrench   │ x  ▲ human
    InteractionLowPass (3.20) ◄── WrenchSplitter (3.19) ◄── MomentumObserver ◄─┘                  │    │ pushes
                                     ▲ buttons    ▲ x_meas      ▲ x_meas                          │    │
                                  SensorRing ◄────┴──── StateMeasurement (8 ms) ◄─────────────────┘    │
                                     ▲ contact forces ◄───────────────────────────── HumanContact ─────┘

``Simulate`` runs it and the chapter-3 ``PushAnalysis`` measures each push's displacement and the continuity
of the reference. Writes metrics.json, the figures, scenario.yaml, diagram.dot and diagram.svg into --out.

    diagrams/sensor_ring_interaction.py [--out DIR] [--duration S]
"""

from pydrake.systems.analysis import SimulatorConfig
from pydrake.systems.framework import DiagramBuilder

from _script import parse_args, report, write_diagram
from drake_hri.admittance import AdmittanceParams, InteractionLowPassParams
from drake_hri.analysis.sensor_ring import PushAnalysis
from drake_hri.control.geometric import GeometricControllerParams
from drake_hri.observers import MomentumObserverParams
from drake_hri.splitter import WrenchSplitterParams
from drake_hri.station import AddVehicleLoop, Scenario, ScenarioHandles, Simulate, VehicleLoopConfig
from drake_hri.station import config as cfg

T_STEP = 0.008   # the thesis' estimator and controller step [s]

LOOP = VehicleLoopConfig(
    vehicle=cfg.Preset(name="thesis_table_3_1"),
    reference=cfg.Hover(position_m=[0.0, 0.0, 1.0]),
    measurement=cfg.SampledState(period_s=T_STEP),
    observer=MomentumObserverParams(period_s=T_STEP, gains_per_s=[5.0] * 6),
    ring=cfg.RingSpec(num_sensors=8, activation_threshold_N=0.1),
    splitter=WrenchSplitterParams(period_s=T_STEP, disturbance_weight=50.0, force_direction="horizontal"),
    interaction_filter=InteractionLowPassParams(time_constant_s=0.35, period_s=T_STEP),
    admittance=AdmittanceParams(mass_kg=1.5, damping_Nspm=1.0, stiffness_Npm=0.0, period_s=T_STEP),
    controller=cfg.Geometric(gains=GeometricControllerParams(period_s=T_STEP)),
    disturbances=[cfg.Push(t_start_s=1.0, t_end_s=3.0, angle_deg=45.0, inward_N=2.0, ramp_s=0.5),    # s2
                  cfg.Push(t_start_s=8.0, t_end_s=8.3, angle_deg=180.0, inward_N=4.0, ramp_s=0.1)])  # s5


def main():
    args = parse_args(__doc__, "sensor_ring_interaction")
    scenario = Scenario(
        description="Pushes on the sensor ring while hovering, S = 0 (sec 3.8.1)", thesis="3.8.1",
        duration_s=args.duration or 16.0, log_period_s=0.02,
        log_periods_s={"buttons": T_STEP, "rpy_d": T_STEP, "position_reference": T_STEP},
        simulator_config=SimulatorConfig(integration_scheme="runge_kutta3", max_step_size=T_STEP, accuracy=1e-8,
                                         use_error_control=True, target_realtime_rate=0.0),
        vehicles={"quadrotor": LOOP}, analysis=PushAnalysis(settle_s=4.0))

    builder = DiagramBuilder()
    loop = AddVehicleLoop(builder, LOOP, name="quadrotor", log_period_s=scenario.log_period_s,
                          log_periods_s=scenario.log_periods_s, duration_s=scenario.duration_s)
    diagram = builder.Build()
    diagram.set_name("sensor_ring_interaction")
    write_diagram(diagram, args.out)

    sim = Simulate(scenario, diagram, ScenarioHandles(loops={"quadrotor": loop}), progress=False)
    report("sensor_ring_interaction", scenario, {"quadrotor": loop}, sim, args.out)


if __name__ == "__main__":
    main()

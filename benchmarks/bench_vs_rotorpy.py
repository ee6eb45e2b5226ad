"""Side by side with RotorPy: a geometric controller at 1 kHz on a 1.5 m circle, 20 simulated seconds each.

    pip install -e '.[bench]'          # RotorPy, the only extra this script needs
    python benchmarks/bench_vs_rotorpy.py [--duration 20] [--repeats 3] [--radius 1.5] [--frequency 0.2]

One process alternates the two simulations ``--repeats`` times and prints each real-time factor (simulated
time / wall time of the simulation alone; building is timed separately) and their ratio per alternation,
and the same factor over the process' CPU time, which a machine shared with other jobs disturbs less.

drake_hri, built from the public API as a user would (the wiring of ``tests/test_geometric.py``): the
table-3.1 quadrotor (``drake_hri.params``) as a continuous MultibodyPlant with Propellers
(``drake_hri.plant.AddMultirotor``), ``ReferenceSource(CircleReference(...))``, the geometric controller
(3.22)-(3.27) with table-3.1 gains at ``period_s = 1e-3`` and ``RotorAllocation``, simulated by Drake's
default ``Simulator`` (error-controlled RK3; the 1 kHz controller bounds its steps to 1 ms). The lower-level
systems are used rather than the station's ``AddVehicleLoop``: they are what the RotorPy loop contains
(vehicle, trajectory, controller, nothing else), whereas the station adds disturbance inputs, logs and the
observer wiring of a thesis scenario.

RotorPy, as its examples run it: ``Environment(Multirotor(hummingbird), SE3Control(hummingbird),
ThreeDCircularTraj(radius=[r, r, 0], freq=[f, f, 0]), sim_rate=1000)``. Each 1 ms step integrates the
rigid body, the rotor-speed lag and its aerodynamic drag with ``scipy.integrate.solve_ivp`` (RK45, its
default tolerances) under a constant command, then evaluates the trajectory, the default mocap and IMU
models and the controller: controller and integration interval are both 1 ms, as on the Drake side.

One untimed 2 s run of each comes first (the first drake_hri run loads its compiled kernels from the
disk cache). Both vehicles start at rest at the circle's start point ``(r, 0, z)``; the circle is flown
counter-clockwise at ``2 pi r f`` m/s from t = 0. The tracking error of the last second is printed so that
a fast but wrong loop cannot pass unnoticed.
"""

import argparse
import math
import time

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_hri.control.allocation import RotorAllocation
from drake_hri.control.geometric import GeometricController, GeometricControllerParams
from drake_hri.params import MultirotorParams
from drake_hri.plant import AddMultirotor
from drake_hri.trajectories import CircleReference, ReferenceSource
from _cli import positive_float

try:
    from rotorpy.controllers.quadrotor_control import SE3Control
    from rotorpy.environments import Environment
    from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
    from rotorpy.vehicles.hummingbird_params import quad_params as hummingbird
    from rotorpy.vehicles.multirotor import Multirotor as RotorPyMultirotor
except ImportError as error:  # pragma: no cover - the optional extra is missing
    raise SystemExit(f"{error}: install the benchmark extra first: pip install -e '.[bench]'")

ALTITUDE_M = 1.0


def drake_hri_run(duration_s: float, radius_m: float, frequency_hz: float) -> dict:
    """The geometric 1 kHz circle on the Drake plant: build and simulation wall times, last-second error."""
    t0 = time.perf_counter()
    params = MultirotorParams.thesis_table_3_1()
    reference = CircleReference(center=[0.0, 0.0, ALTITUDE_M], radius=radius_m,
                                speed=2 * math.pi * radius_m * frequency_hz)
    builder = DiagramBuilder()
    vehicle = AddMultirotor(builder, params, num_external_force_inputs=0, visual=False)  # nothing draws it
    ctrl = builder.AddSystem(GeometricController(params, GeometricControllerParams(period_s=1e-3)))
    alloc = builder.AddSystem(RotorAllocation(params))
    source = builder.AddSystem(ReferenceSource(reference))
    no_disturbance = builder.AddSystem(ConstantVectorSource(np.zeros(6)))
    builder.Connect(source.get_output_port(0), ctrl.position_reference_input)
    builder.Connect(source.get_output_port(1), ctrl.attitude_reference_input)
    builder.Connect(vehicle.state_output, ctrl.x_measured_input)
    builder.Connect(no_disturbance.get_output_port(), ctrl.wrench_dis_input)
    builder.Connect(ctrl.wrench_cmd_output, alloc.wrench_cmd_input)
    builder.Connect(alloc.rotor_command_output, vehicle.rotor_command_input)
    diagram = builder.Build()
    simulator = Simulator(diagram)
    x0 = np.zeros(12)
    x0[:3] = reference.position(0.0)[0]
    vehicle.set_thesis_state(simulator.get_mutable_context(), x0)
    simulator.Initialize()
    build_s = time.perf_counter() - t0

    adapter_context = diagram.GetSubsystemContext(vehicle.adapter, simulator.get_context())
    errors = []
    sim_s = cpu_s = 0.0
    for t in np.concatenate([[duration_s - 1.0], np.linspace(duration_s - 1.0, duration_s, 11)[1:]]):
        t0, c0 = time.perf_counter(), time.process_time()
        simulator.AdvanceTo(t)
        sim_s, cpu_s = sim_s + time.perf_counter() - t0, cpu_s + time.process_time() - c0
        p = vehicle.state_output.Eval(adapter_context)[:3]  # the last second, 10 samples (+ one at its start)
        errors.append(np.linalg.norm(p - reference.position(t)[0]))
    integrator = simulator.get_integrator()
    return {"build_s": build_s, "sim_s": sim_s, "rtf": duration_s / sim_s, "cpu_rtf": duration_s / cpu_s,
            "error_m": max(errors),
            "integrator": type(integrator).__name__, "steps": integrator.get_num_steps_taken()}


def rotorpy_run(duration_s: float, radius_m: float, frequency_hz: float) -> dict:
    """RotorPy's SE3Control on its ThreeDCircularTraj at sim_rate 1 kHz: wall times, last-second error."""
    t0 = time.perf_counter()
    start = np.array([radius_m, 0.0, ALTITUDE_M])
    initial_state = {"x": start, "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]), "w": np.zeros(3),
                     "wind": np.zeros(3), "rotor_speeds": np.full(4, 1788.53)}
    env = Environment(vehicle=RotorPyMultirotor(hummingbird, initial_state=initial_state),
                      controller=SE3Control(hummingbird),
                      trajectory=ThreeDCircularTraj(center=np.array([0.0, 0.0, ALTITUDE_M]),
                                                    radius=np.array([radius_m, radius_m, 0.0]),
                                                    freq=np.array([frequency_hz, frequency_hz, 0.0])),
                      sim_rate=1000)
    build_s = time.perf_counter() - t0
    t0, c0 = time.perf_counter(), time.process_time()
    result = env.run(t_final=duration_s, terminate=False, plot=False, animate_bool=False, verbose=False)
    sim_s, cpu_s = time.perf_counter() - t0, time.process_time() - c0
    last = result["time"] >= result["time"][-1] - 1.0
    error = np.linalg.norm(result["state"]["x"][last] - result["flat"]["x"][last], axis=1).max()
    return {"build_s": build_s, "sim_s": sim_s, "rtf": duration_s / sim_s, "cpu_rtf": duration_s / cpu_s,
            "error_m": float(error),
            "steps": len(result["time"]) - 1, "exit": result["exit"].name}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=20.0, help="simulated seconds per run")
    parser.add_argument("--repeats", type=int, default=3, help="alternations drake_hri / RotorPy")
    parser.add_argument("--radius", type=positive_float, default=1.5, help="circle radius [m]")
    parser.add_argument("--frequency", type=positive_float, default=0.2, help="laps per second (RotorPy's default)")
    args = parser.parse_args(argv)
    if not args.duration > 1.0:
        parser.error(f"--duration = {args.duration}: must be > 1 s (the last second is the error window)")
    if args.repeats < 1:
        parser.error(f"--repeats = {args.repeats}: must be >= 1")
    print(f"circle r = {args.radius} m at {2 * math.pi * args.radius * args.frequency:.3f} m/s, "
          f"{args.duration:g} s simulated per run, controllers at 1 kHz")
    drake_hri_run(2.0, args.radius, args.frequency)  # untimed warm-up: loads the compiled kernels from disk
    rotorpy_run(2.0, args.radius, args.frequency)
    ratios, cpu_ratios = [], []
    for k in range(args.repeats):
        d = drake_hri_run(args.duration, args.radius, args.frequency)
        r = rotorpy_run(args.duration, args.radius, args.frequency)
        ratios.append(d["rtf"] / r["rtf"])
        cpu_ratios.append(d["cpu_rtf"] / r["cpu_rtf"])
        print(f"[{k + 1}] drake_hri: RTF {d['rtf']:6.2f} (CPU {d['cpu_rtf']:6.2f}; {d['sim_s']:6.2f} s wall, build "
              f"{d['build_s']:.2f} s, {d['integrator']} {d['steps']} steps, last-second error {d['error_m']:.3f} m)")
        print(f"    RotorPy:   RTF {r['rtf']:6.2f} (CPU {r['cpu_rtf']:6.2f}; {r['sim_s']:6.2f} s wall, build "
              f"{r['build_s']:.2f} s, {r['steps']} RK45 intervals, last-second error {r['error_m']:.3f} m, "
              f"RotorPy exit status {r['exit']}: {'reached t_final' if r['exit'] == 'TIMEOUT' else 'stopped early'})")
        print(f"    ratio drake_hri / RotorPy: {ratios[-1]:.1f}x (CPU {cpu_ratios[-1]:.1f}x)")
    print(f"ratio over {args.repeats} alternations: {min(ratios):.1f}-{max(ratios):.1f}x "
          f"(median {float(np.median(ratios)):.1f}x; CPU {min(cpu_ratios):.1f}-{max(cpu_ratios):.1f}x)")


if __name__ == "__main__":
    main()

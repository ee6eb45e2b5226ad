"""Benchmark: the wrench-set limit's cost per estimator tick against the admittance's own per-tick work.

    python benchmarks/bench_admittance_limit.py [--ticks N]

One tick of an admittance is its periodic state update plus one evaluation of its reference output (what
the controller reads at its sample). Each variant runs in a diagram of constant sources (the chapter-6
hexarotor: pushed, tilted, its reference already moving, so the rotor-box limit binds); the time is
advanced between evaluations so that every cached output is recomputed, as in a simulation. The limit's
own cost is timed as its call alone (``limited_force`` / ``limited_torque``: reading its inputs and the
compiled kernel), and also as the difference between the limited and the plain admittance's ticks (the
limited one no longer reads the force in its output, so the difference is smaller). Each number is the
lowest median of ``--rounds`` rounds (the machine is shared; ranges vary between runs).
"""

import argparse
import time

import numpy as np
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_hri.admittance import (Admittance, AdmittanceParams, OrientationAdmittance,
                                  OrientationAdmittanceParams, TiltLimit)
from drake_hri.params import MultirotorParams
from drake_hri.wrench_set import RotorWrenchSet, ThrustTiltSet
from _cli import positive_int

ATTITUDE = np.concatenate([[0.1, 0.2, 0.3], [0.0, 0.05, 0.0], np.zeros(3), [0.0, 0.05, 0.0], np.zeros(3)])


def tick_us(system, reference_port, inputs, state, ticks: int, limit_call=None) -> np.ndarray:
    builder = DiagramBuilder()
    builder.AddSystem(system)
    for port, value in inputs:
        source = builder.AddSystem(ConstantVectorSource(np.asarray(value, dtype=float)))
        builder.Connect(source.get_output_port(), port)
    diagram = builder.Build()
    root = diagram.CreateDefaultContext()
    context = system.GetMyContextFromRoot(root)
    context.SetDiscreteState(0, np.asarray(state, dtype=float))
    update = context.get_discrete_state().Clone()
    samples = np.empty(ticks)
    for k in range(ticks + 200):
        root.SetTime(1e-3 * k)                 # invalidates every cached output
        t0 = time.perf_counter()
        if limit_call is None:
            system._update(context, update)    # the periodic event's callback
            reference_port.Eval(context)       # the controller's read
        else:
            limit_call(context)                # the limit alone
        if k >= 200:                           # after a warm-up
            samples[k - 200] = time.perf_counter() - t0
    return 1e6 * samples


def position(limit, ticks, alone=False):
    adm = Admittance(AdmittanceParams(mass_kg=1.0, damping_Nspm=1.0, period_s=1e-3), limit=limit)
    inputs = [(adm.position_reference_input, np.zeros(15)), (adm.F_a_input, [2.8, 4.5, 4.7]),
              (adm.F_a_derivatives_input, np.zeros(6))]
    if limit is not None and limit.needs_attitude:
        inputs += [(adm.attitude_reference_input, ATTITUDE), (adm.tau_a_input, [0.0, 0.05, 0.0])]
    return tick_us(adm, adm.admittance_reference_output, inputs, [0, 0, 0, 2.0, 3.0, 3.0], ticks,
                   adm.limited_force if alone else None)


def orientation(tilt_limit, ticks, alone=False):
    adm = OrientationAdmittance(OrientationAdmittanceParams(), tilt_limit=tilt_limit)
    inputs = [(adm.attitude_reference_input, ATTITUDE), (adm.tau_a_input, [0.1, 0.15, 0.2])]
    return tick_us(adm, adm.admittance_attitude_reference_output, inputs, [0, 0.02, 0, 0, 0.1, 0], ticks,
                   adm.limited_torque if alone else None)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ticks", type=positive_int, default=5000)
    parser.add_argument("--rounds", type=positive_int, default=3)
    args = parser.parse_args()
    hexa = MultirotorParams.thesis_table_6_1()
    quad = MultirotorParams.thesis_table_3_1()
    rotor_box = RotorWrenchSet(hexa, 0.1)
    thrust_tilt = ThrustTiltSet(quad, 0.1, 0.5)
    tilt = TiltLimit(rotor_box.max_hover_tilt_rad())
    variants = {
        "position admittance": lambda: position(None, args.ticks),
        "  with RotorWrenchSet limit": lambda: position(rotor_box, args.ticks),
        "  RotorWrenchSet limit alone": lambda: position(rotor_box, args.ticks, alone=True),
        "  with ThrustTiltSet limit": lambda: position(thrust_tilt, args.ticks),
        "  ThrustTiltSet limit alone": lambda: position(thrust_tilt, args.ticks, alone=True),
        "orientation admittance": lambda: orientation(None, args.ticks),
        "  with TiltLimit": lambda: orientation(tilt, args.ticks),
        "  TiltLimit alone": lambda: orientation(tilt, args.ticks, alone=True),
    }
    medians = {}
    for name, timed in variants.items():
        rounds = [timed() for _ in range(args.rounds)]
        medians[name] = min(float(np.median(us)) for us in rounds)
        print(f"{name:32s} median {medians[name]:6.1f} us per tick (rounds: "
              + ", ".join(f"{np.median(us):.1f}" for us in rounds) + ")")
    for plain, limit in (("position admittance", "RotorWrenchSet"), ("position admittance", "ThrustTiltSet"),
                         ("orientation admittance", "TiltLimit")):
        alone = medians[f"  {limit} limit alone" if limit != "TiltLimit" else "  TiltLimit alone"]
        with_limit = medians[f"  with {limit} limit" if limit != "TiltLimit" else "  with TiltLimit"]
        print(f"{limit:15s} alone {alone:5.1f} us = {100 * alone / medians[plain]:3.0f} % of the {plain}'s tick; "
              f"tick with it - without: {with_limit - medians[plain]:+5.1f} us")


if __name__ == "__main__":
    main()

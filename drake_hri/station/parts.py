"""From the schema's parts to the library's objects: vehicle parameters and reference trajectories."""

from __future__ import annotations

import math
import typing

import numpy as np
from pydrake.math import RollPitchYaw

from drake_hri import design
from drake_hri.disturbances import WrenchStep, frame_rotation
from drake_hri.params import MultirotorParams
from drake_hri.station import config as cfg
from drake_hri.trajectories import CircleReference, HoverReference, SinusoidReference, WaypointReference

TILTED_BASES = ("sec_5_5", "table_5_2")
TILT_SOURCES = ("given", "optimized")


def lifted(params: MultirotorParams) -> MultirotorParams:
    """``params`` with its rotor bounds lifted to [-10 u_max, 10 u_max]."""
    u_max = float(np.max(params.u_max))
    return params.with_rotor_bounds(u_min=-10 * u_max, u_max=10 * u_max)


def physical_params(spec: cfg.VehicleSpec) -> MultirotorParams:
    """The real vehicle of ``spec`` (its preset's rotor bounds, given tilts), whatever bounds are flown."""
    if isinstance(spec, cfg.Preset):
        return MultirotorParams.preset(spec.name)
    if isinstance(spec, cfg.SameDynamicsQuadrotor):
        like = MultirotorParams.preset(spec.like)
        rotor = like.rotors[0]
        return MultirotorParams.quadrotor(
            name=f"quadrotor_like_{spec.like}", mass_kg=like.mass_kg,
            inertia_diag=tuple(np.diag(like.inertia_matrix)), arm_length_m=spec.arm_length_m,
            k_f=rotor.k_f, k_m=rotor.k_m)
    if spec.base not in TILTED_BASES:
        raise ValueError(f"vehicle.base = {spec.base!r}: must be one of {list(TILTED_BASES)}")
    if spec.tilt_source not in TILT_SOURCES:
        raise ValueError(f"vehicle.tilt_source = {spec.tilt_source!r}: must be one of {list(TILT_SOURCES)}")
    for name in ("alpha_deg", "beta_deg"):
        if not 0 <= getattr(spec, name) < 90:
            raise ValueError(f"vehicle.{name} = {getattr(spec, name)!r}: must lie in [0, 90) deg")
    base = (MultirotorParams.thesis_table_5_2() if spec.base == "table_5_2"
            else MultirotorParams.thesis_sec_5_5())
    return design.with_pattern(base, math.radians(spec.alpha_deg), math.radians(spec.beta_deg),
                               design.SignPattern.configuration_b())


def vehicle_params(spec: cfg.VehicleSpec, *, reference=None, steps: typing.Sequence[WrenchStep] = (),
                   duration_s: float = 0.0):
    """(flown params, optimisation result or None) of ``spec``; an optimised tilt needs the loop's
    reference, wrench steps and duration."""
    params = physical_params(spec)
    result = None
    if isinstance(spec, cfg.TiltedHexarotor) and spec.tilt_source == "optimized":
        params, result = optimized_tilts(spec, params, reference, steps, duration_s)
    return (lifted(params) if spec.lift_rotor_bounds else params), result


def external_wrench_function(steps: typing.Sequence[WrenchStep], reference):
    """t -> [f_W; tau_B] of the steps, evaluated at the reference attitude (for design.required_wrenches)."""
    def wrench(t):
        R = reference.rotation(t)
        rpy = RollPitchYaw(R).vector()
        out = np.zeros(6)
        for s in steps:
            if s.t_start_s <= t < s.t_end_s:
                R_WF = frame_rotation(s.frame, rpy)
                f_W = R_WF.multiply(np.asarray(s.force_N, float))
                tau_W = R_WF.multiply(np.asarray(s.torque_Nm, float))
                out[:3] += f_W
                out[3:] += R.inverse().multiply(tau_W) + np.cross(s.point_B_m, R.inverse().multiply(f_W))
        return out
    return wrench


def optimized_tilts(spec: cfg.TiltedHexarotor, base: MultirotorParams, reference, steps, duration_s: float):
    """(params, TiltOptimizationResult): least-effort configuration-(b) tilts for the run, u bounds enforced
    ((5.26)-(5.29); sampled every ``optimizer_sample_period_s``, at the end of the run and just inside every
    wrench step window's edges)."""
    if not 0 <= spec.optimizer_margin < 1:
        raise ValueError(f"vehicle.optimizer_margin = {spec.optimizer_margin!r}: must lie in [0, 1)")
    if not spec.optimizer_sample_period_s > 0:
        raise ValueError(f"vehicle.optimizer_sample_period_s = {spec.optimizer_sample_period_s!r}: must be > 0")
    t = np.arange(0.0, duration_s + 1e-9, spec.optimizer_sample_period_s)
    edges = [s.t_start_s for s in steps] + [min(s.t_end_s, duration_s) - 1e-6 for s in steps]
    t = np.unique(np.concatenate([t, [duration_s], [e for e in edges if 0 <= e <= duration_s]]))
    samples = design.required_wrenches(base, reference, t, external_wrench_function(steps, reference))
    hover_share = base.weight_N / sum(r.k_f for r in base.rotors)
    result = design.optimize_tilts(base, samples, design.SignPattern.configuration_b(),
                                   u_lower=spec.optimizer_margin * hover_share)
    if not result.feasible:
        raise ValueError(f"vehicle.tilt_source = optimized: no configuration-(b) tilts keep every rotor "
                         f"command in bounds along this reference: {result.message}")
    return design.with_pattern(base, result.alpha_rad, result.beta_rad, result.pattern), result


def _limit(value: float):
    return value if value > 0 else None


def make_reference(spec: cfg.ReferenceSpec):
    """The :class:`~drake_hri.trajectories.Reference` of a reference part."""
    if isinstance(spec, cfg.Hover):
        roll, pitch, yaw = cfg.as_array(spec.rpy_rad, (3,), "reference.rpy_rad")
        return HoverReference(cfg.as_array(spec.position_m, (3,), "reference.position_m"), yaw=yaw, roll=roll,
                              pitch=pitch)
    if isinstance(spec, cfg.Waypoints):
        points = np.asarray(spec.points_m, dtype=float)
        if points.ndim != 2 or points.shape[1] != 3 or len(points) < 2:
            raise ValueError(f"reference.points_m = {spec.points_m!r}: needs at least two [x, y, z] waypoints")
        if spec.euler_order not in ("ZYX", "XYZ"):
            raise ValueError(f"reference.euler_order = {spec.euler_order!r}: must be 'ZYX' or 'XYZ'")
        rpys = None
        if spec.rpys_rad:
            rpys = cfg.as_array(spec.rpys_rad, points.shape, "reference.rpys_rad")
        return WaypointReference(points, rpys=rpys, v_max=_limit(spec.v_max_mps), a_max=_limit(spec.a_max_mps2),
                                 rpy_rate_max=_limit(spec.rate_max_radps),
                                 rpy_accel_max=_limit(spec.accel_max_radps2), dwell=spec.dwell_s,
                                 start_time=spec.start_s, euler_order=spec.euler_order)
    if isinstance(spec, cfg.Circle):
        return CircleReference(cfg.as_array(spec.center_m, (3,), "reference.center_m"), spec.radius_m,
                               spec.speed_mps, ramp_time=spec.ramp_s)
    return SinusoidReference(spec.amplitude_m, spec.frequency_radps, spec.phase_rad, spec.offset_m,
                             yaw_amplitude=spec.yaw_amplitude_rad, yaw_frequency=spec.yaw_frequency_radps,
                             yaw_offset=spec.yaw_offset_rad, ramp_time=spec.ramp_s)

"""``drake-hri interact`` headless: presses through the same Meshcat controls a person uses.

The oracles are the loop's own physics: with S = 0 the admittance (3.21) M e'' + D e' = F_a comes to rest
``(1/D) * integral(F_a)`` away, where F_a is the interaction part of the observer's estimate, a first-order
response (time constant 1/K_I) to the push while the buttons are pressed: for a push F held T seconds,
``F (T - (1 - exp(-K_I T)) / K_I)``. With S = 0.5 it is a damped oscillator back to the start.
"""

from __future__ import annotations

import io
import math
import os
import time

import numpy as np
import pytest

from drake_hri import interact
from drake_hri.interact import (DIRECTION, FORCE, GUST, HEIGHT, PACING_TOLERANCE, POINT, PUSH, RESET, STIFFNESS,
                                TWIST, VERTICAL, InteractiveSession, click)
from drake_hri.viz import StartMeshcat


@pytest.fixture(scope="module")
def meshcat():
    return StartMeshcat()


def _session(meshcat, vehicle="quadrotor", **kwargs):
    meshcat.Delete()
    meshcat.DeleteAddedControls()
    return InteractiveSession(vehicle, meshcat=meshcat, realtime_rate=0.0, **kwargs)


def _push_at_plus_x(meshcat, force_N=5.0):
    """A push toward the centre at the ring's +X point (s_1): inward direction 0 deg at 0 deg."""
    meshcat.SetSliderValue(POINT, 0.0)
    meshcat.SetSliderValue(FORCE, force_N)
    meshcat.SetSliderValue(DIRECTION, 0.0)


def test_push_moves_along_minus_x_and_stays_with_zero_stiffness(meshcat):
    s = _session(meshcat, stiffness_Npm=0.0)
    s.advance(1.0)
    p0 = s.position()
    _push_at_plus_x(meshcat)
    click(meshcat, PUSH)
    track = []
    for _ in range(5):
        s.advance(0.1)
        track.append(s.position())
    click(meshcat, PUSH)  # release
    track = np.array(track)
    assert np.all(np.diff(track[:, 0]) < 0), "x decreases while the push is held"
    s.advance(10.0)
    stopped = s.position()
    s.advance(5.0)
    assert np.linalg.norm(s.position() - stopped) < 0.05
    # Rest displacement of (3.21) with S = 0 (module docstring), K_I = 5/s, D = 1, a 0.5 s push of 5 N.
    K, D, F, T = 5.0, s.config.admittance.damping_Nspm, 5.0, 0.5
    expected = F * (T - (1 - math.exp(-K * T)) / K) / D
    moved = stopped - p0
    print(f"S = 0: moved {moved} m (rest displacement of (3.21): {expected:.4f} m), "
          f"{np.linalg.norm(s.position() - stopped):.4f} m in the 5 s after stopping")
    assert moved[0] < 0
    assert abs(-moved[0] - expected) < 0.15 * expected, (moved, expected)
    assert abs(moved[1]) < 0.02 * expected


def test_push_returns_with_stiffness(meshcat):
    s = _session(meshcat, stiffness_Npm=0.5)
    s.advance(1.0)
    p0 = s.position()
    _push_at_plus_x(meshcat)
    click(meshcat, PUSH)
    s.advance(0.5)
    click(meshcat, PUSH)
    assert s.position()[0] < p0[0] - 0.05
    s.advance(15.0)
    print(f"S = 0.5: {np.linalg.norm(s.position() - p0):.4f} m from the start 15 s after the release")
    assert np.linalg.norm(s.position() - p0) < 0.10


def _fraction(part, truth):
    """Mean projection of ``part`` on ``truth`` over the mean of |truth|^2 (1: all of it)."""
    return float(np.mean(np.sum(part * truth, axis=1)) / np.mean(np.sum(truth * truth, axis=1)))


def test_splitter_tells_push_from_gust(meshcat):
    """The issue's 5 N push toward the centre at s_1, held 3 s with the gust on (0.5-1.5 N along y_H).

    The hand pushes in the ring's plane (B), so the push toward the centre passes through the centre of mass:
    no moment however far the vehicle pitches while it accelerates. (Held in H instead, horizontal in W, it
    had the pitch moment L F sin(theta) = 0.34 m * 5 N * sin(theta) at the pitch theta the push causes, which
    raised theta further: 0.39 rad 0.25 s into the push, pi/2 after 1.75 s, then the fall.)"""
    s = _session(meshcat, stiffness_Npm=0.0)
    s.advance(1.0)
    _push_at_plus_x(meshcat)
    click(meshcat, PUSH)
    click(meshcat, GUST)
    s.advance(3.0)
    logs = s.logs()
    window = lambda series: series.values[(series.t >= 2.0) & (series.t <= 4.0)]  # noqa: E731 - after 5 tau
    push_W = window(logs["human_true"])[:, :3]
    gust_W = window(logs["gust_true"])[:, :3]
    yaw = window(logs["x"])[:, 5]
    int_W = window(logs["wrench_int_W"])[:, :3]
    dis_H = window(logs["wrench_dis_H"])[:, :3]
    dis_W = np.column_stack([np.cos(yaw) * dis_H[:, 0] - np.sin(yaw) * dis_H[:, 1],
                             np.sin(yaw) * dis_H[:, 0] + np.cos(yaw) * dis_H[:, 1], dis_H[:, 2]])
    assert np.allclose(np.linalg.norm(push_W, axis=1), 5.0, atol=1e-9)
    assert np.min(np.linalg.norm(gust_W, axis=1)) >= 0.5 - 1e-9
    share_int, share_dis = _fraction(int_W, push_W), _fraction(dis_W, gust_W)
    print(f"interaction share of the push {share_int:.3f}, disturbance share of the gust {share_dis:.3f}")
    assert share_int >= 0.9
    assert share_dis >= 0.9
    assert abs(_fraction(int_W, gust_W)) < 0.1 and abs(_fraction(dis_W, push_W)) < 0.1


def test_stiffness_slider_rebuilds_with_the_state_kept(meshcat):
    s = _session(meshcat, stiffness_Npm=0.0)
    s.advance(1.0)
    _push_at_plus_x(meshcat)
    click(meshcat, PUSH)
    s.advance(0.5)
    click(meshcat, PUSH)
    s.advance(8.0)
    before, t = s.position(), s.context.get_time()
    meshcat.SetSliderValue(STIFFNESS, 0.5)
    s.advance(s.chunk_s)
    assert s.rebuilds == 1 and s.stiffness_Npm == 0.5
    # Both builds leave out the loop's systems that nothing reads (the saturation flags, the zero truth).
    leaves = {system.get_name() for system in s.diagram.GetSystems()}
    assert leaves and not {f"{s.loop.name}/allocation/flags", f"{s.loop.name}/disturbance_truth"} & leaves
    assert s.context.get_time() == pytest.approx(t + s.chunk_s)
    assert np.linalg.norm(s.position() - before) < 0.01   # continues from where it was
    assert float(np.max(s.config.admittance.stiffness)) == 0.5
    s.advance(15.0)
    assert np.linalg.norm(s.position()[:2]) < 0.10   # the spring pulls it back to the hover point


def test_reset_puts_the_vehicle_back(meshcat):
    s = _session(meshcat)
    s.advance(0.5)
    p0 = s.position()
    _push_at_plus_x(meshcat, force_N=2.0)
    click(meshcat, PUSH)
    s.advance(2.0)
    assert np.linalg.norm(s.position() - p0) > 0.2
    click(meshcat, RESET)
    s.advance(s.chunk_s)
    assert meshcat.GetButtonClicks(PUSH) == 0   # the hand let go
    s.advance(1.0)
    assert np.linalg.norm(s.position() - p0) < 0.01


def test_hexarotor_twist_torque(meshcat):
    s = _session(meshcat, "hexarotor")
    assert s.fully_actuated
    _push_at_plus_x(meshcat, force_N=2.0)
    meshcat.SetSliderValue(TWIST, 0.3)   # with the 2 N push, inside what the rotors resist: not scaled
    click(meshcat, PUSH)
    s.advance(0.3)
    assert s.push_scale() == 1.0
    assert not [n for n in meshcat.GetButtonNames() if n.startswith("push scaled to ")]
    truth = s.logs()["human_true"]
    held = truth.values[truth.t > 0.1]
    # [f_W; tau_B]: the force at +x_B along -x_H has no moment about the centre of mass; the twist is tau_z.
    assert np.allclose(held[:, 5], 0.3, atol=0.006)
    assert np.allclose(np.linalg.norm(held[:, :3], axis=1), 2.0, atol=1e-9)


def test_bad_arguments_name_the_field(meshcat):
    with pytest.raises(ValueError, match="--vehicle 'tricopter'"):
        interact.loop_config("tricopter")
    with pytest.raises(ValueError, match="--stiffness -1"):
        interact.loop_config("quadrotor", stiffness_Npm=-1.0)
    with pytest.raises(ValueError, match="needs a ring"):
        interact.loop_config(scenario="hover")
    with pytest.raises(ValueError, match="realtime_rate"):
        InteractiveSession(meshcat=meshcat, realtime_rate=-1.0)


@pytest.mark.serial   # the wall clock is the measurement: no other test may take a core meanwhile
@pytest.mark.parametrize("vehicle", ["quadrotor", "hexarotor"])
def test_pacing_holds_real_time(meshcat, vehicle):
    """Simulated / wall time within 2 % of 1 at real-time pacing, over 6 s from the pacing origin.

    ``run`` measures from ``ResetStatistics`` (the pacing clock's origin), so the ratio's error is the lag
    at the end over the window: a scheduling hiccup of the shared machine costs ``hiccup / 6 s`` (the 2 %
    allow 120 ms), not ``hiccup / window`` of a short sample, and Drake's pacing makes up for it when the
    simulation can run faster than real time (it sleeps only while ahead)."""
    s = _session(meshcat, vehicle)
    s.advance(1.0)   # as fast as possible: the first steps (caches, first Meshcat messages) are slower
    s.set_realtime_rate(1.0)
    cpu0 = time.process_time()
    rate = s.run(6.0)
    cpu_per_s = (time.process_time() - cpu0) / 6.0   # this process' CPU time per simulated second
    print(f"{vehicle}: simulated/wall = {rate:.4f} over 6 s, {cpu_per_s:.2f} CPU s per simulated s")
    # The loop needs less than a core to keep up (CPU time does not depend on the other processes' load) ...
    assert cpu_per_s < 0.9, f"{vehicle}: {cpu_per_s:.2f} CPU s per simulated s: too slow for real time"
    # ... and, given it, the pacing holds (a failure here with the line above passing: more busy processes
    # than cores on the machine, which the message shows)
    assert abs(rate - 1.0) < 0.02, (f"{vehicle}: simulated/wall = {rate:.4f} with {cpu_per_s:.2f} CPU s per "
                                    f"simulated s, load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    assert not s.behind


@pytest.mark.serial   # back at 1x it must keep up with the wall clock
def test_falling_behind_is_said_on_screen_and_in_the_terminal(meshcat):
    """Asked for 1000x real time (no machine flies this loop that fast), ``run`` says it is behind, in the
    terminal and as a control-panel entry; back at 1x it takes the entry away."""
    s = _session(meshcat)
    s.set_realtime_rate(1000.0)
    out = io.StringIO()
    rate = s.run(1.0, report_every_s=0.5, out=out)
    assert rate < PACING_TOLERANCE * 1000.0 and s.behind
    shown = [name for name in meshcat.GetButtonNames() if name.startswith("behind real time (")]
    assert len(shown) == 1 and f"drake-hri interact: {shown[0]}; the view is slower" in out.getvalue()
    s.set_realtime_rate(1.0)
    s.run(2.0, out=out)   # 1 s windows at 1x: on time again
    assert not s.behind and shown[0] not in meshcat.GetButtonNames()


def test_run_lands_on_its_end_time(meshcat):
    """``run(3)`` in 1 s windows of 0.05 s chunks ends at exactly t0 + 3 (the sum of sixty 0.05 s chunks is
    2.9999999999999964: a loop on the accumulated remainder never ended, in a notebook cell or not)."""
    s = _session(meshcat)
    s.advance(0.5)
    s.run(3.0, out=io.StringIO())
    assert s.context.get_time() == 3.5
    s.run(0.0)
    assert s.context.get_time() == 3.5
    with pytest.raises(ValueError, match="report_every_s = 0"):
        s.run(1.0, report_every_s=0.0)


def test_scenario_option_flies_its_first_vehicle_without_its_script():
    from drake_hri import scenarios
    config, _ = interact.loop_config(scenario="ch3_circle_stiffness", stiffness_Npm=0.1)
    scripted = scenarios.load("ch3_circle_stiffness").vehicles["S0"]
    assert scripted.disturbances and config.disturbances == []
    assert config.reference == scripted.reference
    assert float(np.max(config.admittance.stiffness)) == 0.1


def test_command_refuses_a_bad_stiffness_before_starting_a_server(capsys):
    import argparse
    sub = argparse.ArgumentParser(prog="drake-hri").add_subparsers(dest="command")
    interact.add_interact_parser(sub)
    args = sub._name_parser_map["interact"].parse_args(["--stiffness", "-2"])
    assert interact.run_interact(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("drake-hri: error: --stiffness -2.0") and "http" not in err


def test_hexarotor_push_off_the_ring(meshcat):
    """At p_B = [L, 0, h] the hand's force has the moment p_B x f_B about the centre of mass (what it reports,
    in B; ~[0, -h F, 0] for the level vehicle), and no button closes (the point is off the ring)."""
    from pydrake.math import RollPitchYaw
    s = _session(meshcat, "hexarotor")
    _push_at_plus_x(meshcat, force_N=2.0)
    meshcat.SetSliderValue(HEIGHT, 0.1)
    click(meshcat, PUSH)
    s.advance(0.2)
    logs = s.logs()
    assert np.array_equal(logs["human_true"].t, logs["x"].t)
    held = logs["human_true"].values[logs["human_true"].t > 0.05]
    rpy = logs["x"].values[logs["x"].t > 0.05][:, 3:6]
    p_B = np.array([s.loop.params.ring_radius_m, 0.0, 0.1])
    for wrench, angles in zip(held, rpy):
        R_WB = RollPitchYaw(angles).ToRotationMatrix().matrix()
        # (the hand reads the attitude from the loop's 1 ms sample, the log the plant's state: 1e-3 apart)
        np.testing.assert_allclose(wrench[3:], np.cross(p_B, R_WB.T @ wrench[:3]), atol=1e-3)
    np.testing.assert_allclose(held[:, 4], -0.1 * 2.0, atol=0.02)   # ~ -h F: the vehicle stays nearly level
    assert np.all(logs["buttons"].values == 0.0)


def _hold_corner(meshcat, s, corner, hold_s=2.0, after_s=4.0):
    """Presses ``corner`` (slider name -> value, each at an end of its range) for ``hold_s`` after 1 s of
    hover, then lets go for ``after_s``; returns the logs and the hand's scale while held."""
    s.advance(1.0)
    for name, value in corner.items():
        meshcat.SetSliderValue(name, value)
    click(meshcat, PUSH)
    s.advance(hold_s)
    scale = s.push_scale()
    shown = [n for n in meshcat.GetButtonNames() if n.startswith("push scaled to ")]
    click(meshcat, PUSH)
    s.advance(after_s)
    return s.logs(), scale, shown


def _slider_ends(meshcat, name):
    """(min, max) of a slider as the panel clamps it (SetSliderValue clamps to the range)."""
    ends = []
    for value in (-1e9, 1e9):
        meshcat.SetSliderValue(name, value)
        ends.append(meshcat.GetSliderValue(name))
    return ends


# The largest push and twist the hexarotor's sliders allow: every push slider at an end of its range, the
# direction along the ring's tangent (the largest moment about z_B) or the inward normal.
_HEXAROTOR_CORNERS = [
    {POINT: 0.0, DIRECTION: 0.0, FORCE: "max", VERTICAL: "max", TWIST: "max", HEIGHT: "min"},
    {POINT: 45.0, DIRECTION: -90.0, FORCE: "max", VERTICAL: "min", TWIST: "min", HEIGHT: "min"},
]


@pytest.mark.parametrize("corner", _HEXAROTOR_CORNERS, ids=["inward", "tangent"])
def test_hexarotor_survives_the_largest_push_and_twist_the_sliders_allow(meshcat, corner):
    """Held 2 s, the controls' wrench is scaled into the rotor box kept for the push (MeshcatHand): its need
    ``[m g e3 - s f_B; -s tau_B]`` lies inside, so the rotor commands never leave [u_min, u_max] (no
    saturation: the request itself stays inside) and the attitude stays level. (Unscaled, a 5 N push with a
    0.2 N m twist drove rotors 2 and 5 to u = 0 within 20 ms, roll reached 0.27 rad at 0.3 s and the vehicle
    turned over; 2 N with 2 N m did the same.) The bound
    0.1 rad on roll and pitch is below the tilt at which merely hovering needs rotor commands outside that
    box (RotorWrenchSet.max_hover_tilt_rad at the same margin), so the vehicle keeps room to level off."""
    from drake_hri.interact import RESIST_MARGIN
    from drake_hri.wrench_set import RotorWrenchSet
    corner = dict(corner)
    s = _session(meshcat, "hexarotor")
    for name, value in corner.items():
        if isinstance(value, str):
            corner[name] = _slider_ends(meshcat, name)[value == "max"]
    assert (corner[FORCE], abs(corner[TWIST]), abs(corner[VERTICAL]), abs(corner[HEIGHT])) == (10.0, 2.0, 5.0, 0.2)
    params = s.loop.params
    box = RotorWrenchSet(params, RESIST_MARGIN)
    assert box.max_hover_tilt_rad() > 0.1
    logs, scale, shown = _hold_corner(meshcat, s, corner)
    hand = s.loop.systems["hand"]
    command = np.array([1.0, corner[POINT], corner[FORCE], corner[DIRECTION], corner[VERTICAL], corner[TWIST],
                        corner[HEIGHT]])
    p_B, f_B, tau_B = hand.push_B(command)
    w = np.concatenate([f_B, np.cross(p_B, f_B) + tau_B])
    hover = np.array([0.0, 0.0, params.mass_kg * params.gravity_mps2, 0.0, 0.0, 0.0])
    # The sliders ask for more than the rotors resist; the scaled push sits on the box's boundary.
    assert not box.contains(hover - w) and 0.0 < scale < 1.0
    u_scaled = box.rotor_commands(hover - scale * w)
    assert np.min(np.minimum(u_scaled - box.u_lo, box.u_hi - u_scaled)) == pytest.approx(0.0, abs=1e-6 * box.u_hi.max())
    assert shown == [f"push scaled to {math.floor(100 * scale)} %: the most the rotors resist"]
    truth = logs["human_true"]
    held = truth.values[(truth.t > 1.1) & (truth.t < 2.9)]
    np.testing.assert_allclose(held[:, 5], scale * w[5], atol=0.02 * abs(w[5]))   # tau_z in B, the vehicle ~level
    np.testing.assert_allclose(np.linalg.norm(held[:, :3], axis=1), scale * np.linalg.norm(f_B), rtol=1e-9)
    x, u, sat = logs["x"], logs["rotor_command"].values, logs["saturation"].values
    tilt = np.abs(x.values[:, 3:5])
    print(f"hexarotor {corner}: s = {scale:.3f}, max |roll|, |pitch| = {tilt.max():.4f} rad, "
          f"u in [{u.min():.0f}, {u.max():.0f}] of [{params.u_min.min():.0f}, {params.u_max.max():.0f}]")
    assert tilt.max() < 0.1
    assert np.all(sat == 0.0)
    assert np.all(u >= params.u_min - 1e-9) and np.all(u <= params.u_max + 1e-9)
    # After the release: level and at rest again (S = 0: where the admittance left it).
    after = x.t > x.t[-1] - 1.0
    assert np.max(tilt[after]) < 1e-3
    assert np.max(np.linalg.norm(x.values[after][:, 6:12], axis=1)) < 0.05
    assert not [n for n in meshcat.GetButtonNames() if n.startswith("push scaled to ")]


# The quadrotor's pushes at the ends of its sliders (it has no twist or height sliders): inward with the
# vertical component up or down, and along the tangent (a moment about z_B the rotors can hardly make).
_QUADROTOR_CORNERS = [
    {POINT: 0.0, DIRECTION: 0.0, FORCE: "max", VERTICAL: "max"},
    {POINT: 0.0, DIRECTION: 0.0, FORCE: "max", VERTICAL: "min"},
    {POINT: 45.0, DIRECTION: 90.0, FORCE: "max", VERTICAL: 0.0},
]


@pytest.mark.parametrize("corner", _QUADROTOR_CORNERS, ids=["inward_up", "inward_down", "tangent"])
def test_quadrotor_survives_the_largest_push_the_sliders_allow(meshcat, corner):
    """Held 2 s, the controls' push is scaled to the most the hovering quadrotor resists, tilted
    (wrench_set.TiltedHoverSet): at the scaled push, the thrust that balances weight and push in B
    (|T e3 + s f_B| = m g) and the torque -s tau_B need rotor commands (Drake's allocation solve) inside the
    box kept for the feedback, or the tilt is at its bound, and a little more push would not be. The rotors
    never saturate, the tilt stays below 1 rad and the vehicle levels off after the release. (Unscaled, the inward corners
    turned it over, roll or pitch reaching pi, and the tangent one drove it off at 29 m/s.)"""
    from drake_hri.geometry import solve_rotor_commands
    from drake_hri.interact import RESIST_MARGIN
    from drake_hri.wrench_set import TiltedHoverSet
    corner = dict(corner)
    s = _session(meshcat, "quadrotor")
    for name, value in corner.items():
        if isinstance(value, str):
            corner[name] = _slider_ends(meshcat, name)[value == "max"]
    logs, scale, shown = _hold_corner(meshcat, s, corner)
    params = s.loop.params
    command = np.array([1.0, corner[POINT], corner[FORCE], corner[DIRECTION], corner[VERTICAL], 0.0, 0.0])
    p_B, f_B, _ = s.loop.systems["hand"].push_B(command)
    tau_B = np.cross(p_B, f_B)
    weight = params.mass_kg * params.gravity_mps2
    span = params.u_max - params.u_min
    lo, hi = params.u_min + RESIST_MARGIN * span, params.u_max - RESIST_MARGIN * span
    max_tilt = TiltedHoverSet(params).max_tilt_rad

    def slack(k):
        """The smallest distance to a bound (rotor box, tilt) of hovering against k times the push."""
        f = k * f_B
        thrust = -f[2] + math.sqrt(weight ** 2 - f[0] ** 2 - f[1] ** 2)
        assert np.linalg.norm(thrust * np.array([0, 0, 1.0]) + f) == pytest.approx(weight, rel=1e-12)
        u = solve_rotor_commands(params, [0, 0, thrust, *(-k * tau_B)], enforce_bounds=False)
        tilt = math.asin(math.hypot(f[0], f[1]) / weight)
        return min(np.min((u - lo) / span), np.min((hi - u) / span), (max_tilt - tilt) / max_tilt)

    assert 0.0 < scale < 1.0
    assert slack(scale) == pytest.approx(0.0, abs=1e-6) and slack(1.001 * scale) < 0.0
    assert shown == [f"push scaled to {math.floor(100 * scale)} %: the most the rotors resist"]
    truth = logs["human_true"]
    held = truth.values[(truth.t > 1.1) & (truth.t < 2.9)]
    np.testing.assert_allclose(np.linalg.norm(held[:, :3], axis=1), scale * np.linalg.norm(f_B), rtol=1e-9)
    x, sat = logs["x"], logs["saturation"].values
    assert np.all(sat == 0.0)
    tilt = np.max(np.abs(x.values[:, 3:5]), axis=1)
    assert tilt.max() < 1.0
    # After the release the admittance (S = 0) brings the reference to rest with the time constant M / D
    # = 1.5 s, and the vehicle levels off as it slows: the tilt falls from one second to the next.
    last, before = x.t > x.t[-1] - 1.0, (x.t > x.t[-1] - 2.0) & (x.t <= x.t[-1] - 1.0)
    assert tilt[last].max() < min(0.1, tilt[before].max())
    assert np.linalg.norm(x.values[-1, 6:9]) < 0.5

"""Every vehicle of a run told apart in its Meshcat replay: a colour each, shown by a pin above the vehicle and
a legend in the page, and a display offset for vehicles that would overlap (ch2's compensated and
uncompensated vehicles hover at the same point).

The offsets move the drawing only (``/drake/<vehicle>`` is the MeshcatVisualizer's root of that vehicle):
metrics, logs and figures keep the simulated positions; the legend lists each offset.
"""

from __future__ import annotations

import dataclasses
import html
import typing

import numpy as np
from pydrake.geometry import Rgba, Sphere
from pydrake.math import RigidTransform

#: Vehicles whose simultaneous positions come closer than this [m] are drawn apart by it: more than the span of
#: every thesis vehicle (arms of at most 0.4 m, plus the rotors).
SEPARATION_M = 1.0
#: The pin: a sphere of this radius [m] this high above the vehicle's centre of mass [m].
PIN_RADIUS_M, PIN_HEIGHT_M = 0.06, 0.4
#: Colours of the vehicles, in order (matplotlib's tab10 blue, orange, green, red, purple, brown, pink, grey).
COLORS = ((0.12, 0.47, 0.71), (1.0, 0.50, 0.05), (0.17, 0.63, 0.17), (0.84, 0.15, 0.16), (0.58, 0.40, 0.74),
          (0.55, 0.34, 0.29), (0.89, 0.47, 0.76), (0.50, 0.50, 0.50))


@dataclasses.dataclass(frozen=True)
class VehicleLabel:
    """How one vehicle is drawn: its Meshcat path, colour (r, g, b in [0, 1]) and display offset [m, W]."""

    name: str
    path: str
    color: typing.Tuple[float, float, float]
    offset_m: typing.Tuple[float, float, float]


def display_offsets(positions: typing.Mapping[str, typing.Tuple[np.ndarray, np.ndarray]],
                    separation_m: float = SEPARATION_M) -> typing.Dict[str, np.ndarray]:
    """Offsets along +y (multiples of ``separation_m``) such that no two vehicles' drawn positions come closer
    than ``separation_m`` at the same time; the first vehicle, and any that never comes close, stay put.

    Args:
        positions: vehicle -> (times [s], positions N x 3 [m, W]).
    """
    placed: typing.Dict[str, np.ndarray] = {}
    for name, (t, p) in positions.items():
        p = np.asarray(p, float).reshape(len(t), 3)
        k = 0
        while True:
            offset = np.array([0.0, k * separation_m, 0.0])
            if all(_min_distance(t, p + offset, *positions[other], placed[other]) >= separation_m
                   for other in placed):
                break
            k += 1
        placed[name] = offset
    return placed


def _min_distance(t, p, t_other, p_other, offset_other) -> float:
    """Smallest distance between two tracks at the same times (the other track interpolated at ``t``)."""
    p_other = np.asarray(p_other, float).reshape(len(t_other), 3) + offset_other
    if len(t) == 0 or len(t_other) == 0:
        return np.inf
    other = np.column_stack([np.interp(t, t_other, p_other[:, k]) for k in range(3)])
    return float(np.min(np.linalg.norm(p - other, axis=1)))


def label_vehicles(meshcat, logs, names: typing.Sequence[str]) -> typing.List[VehicleLabel]:
    """Offsets, colours and pins for the vehicles ``names`` of a finished, recorded run (logs
    ``<name>/x``: the thesis state); republishes the recording with the pins' tracks."""
    tracks = {name: (logs[f"{name}/x"].t, logs[f"{name}/x"].values[:, :3]) for name in names if f"{name}/x" in logs}
    offsets = display_offsets(tracks)
    recording = meshcat.get_mutable_recording()
    fps = recording.frames_per_second()
    labels = []
    for k, (name, (t, p)) in enumerate(tracks.items()):
        color = COLORS[k % len(COLORS)]
        path = f"/drake/{name}"
        offset = offsets[name]
        for root in (path, f"{path}_overlay"):
            if meshcat.HasPath(root):
                meshcat.SetTransform(root, RigidTransform(offset))
        pin = f"{path}/label"
        meshcat.SetObject(pin, Sphere(PIN_RADIUS_M), Rgba(*color, 1.0))
        frames = np.round(np.asarray(t) * fps).astype(int)
        _, first = np.unique(frames, return_index=True)
        for i in first:
            recording.SetTransform(int(frames[i]), pin, RigidTransform(p[i] + [0.0, 0.0, PIN_HEIGHT_M]))
        if len(t):
            meshcat.SetTransform(pin, RigidTransform(p[0] + [0.0, 0.0, PIN_HEIGHT_M]))
        labels.append(VehicleLabel(name=name, path=path, color=color, offset_m=tuple(float(v) for v in offset)))
    meshcat.PublishRecording()
    return labels


def legend_html(labels: typing.Sequence[VehicleLabel]) -> str:
    """A fixed box naming each vehicle with its colour, Meshcat path and display offset."""
    rows = []
    for label in labels:
        r, g, b = (int(round(255 * c)) for c in label.color)
        shift = ("" if not any(label.offset_m) else
                 f" &mdash; drawn shifted by [{', '.join(f'{v:g}' for v in label.offset_m)}] m")
        rows.append(f'<div><span style="display:inline-block;width:0.9em;height:0.9em;border-radius:50%;'
                    f'background:rgb({r},{g},{b});margin-right:0.4em"></span>{html.escape(label.name)} '
                    f'<code style="opacity:0.6">{html.escape(label.path)}</code>{shift}</div>')
    return ('<div id="drake-hri-legend" style="position:fixed;left:10px;bottom:10px;z-index:1000;'
            'background:rgba(255,255,255,0.85);padding:6px 10px;border-radius:4px;font:13px sans-serif">'
            '<b>vehicles</b> (pin colour)' + "".join(rows) + "</div>")


def replay_html(meshcat, logs, names: typing.Sequence[str]) -> str:
    """The recorded run as one HTML page (``Meshcat.StaticHtml``) with every vehicle labelled (see
    :func:`label_vehicles`) and the legend."""
    labels = label_vehicles(meshcat, logs, names)
    page = meshcat.StaticHtml()
    at = page.find("<body>")
    legend = legend_html(labels)
    return page[:at + 6] + legend + page[at + 6:] if at >= 0 else page + legend

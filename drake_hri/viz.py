"""Meshcat set-up and recording, and matplotlib figures in the style of the thesis' plots.

Any Meshcat server this library starts listens on ``localhost`` only (Drake's ``StartMeshcat()`` binds
every interface). Pass ``host="*"`` (or another address) to :func:`StartMeshcat` to choose otherwise.
"""

from __future__ import annotations

import typing

import matplotlib.pyplot as plt
import numpy as np
from pydrake.geometry import Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams

#: Colours of x, y, z (and roll, pitch, yaw) traces, as in the thesis' figures (red, green, blue).
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue", "tab:orange", "tab:purple", "tab:brown")


def StartMeshcat(host: str = "localhost", port: typing.Optional[int] = None) -> Meshcat:
    """Starts a Meshcat server listening on ``host`` (default: localhost only)."""
    params = MeshcatParams(host=host)
    if port is not None:
        params.port = port
    return Meshcat(params)


def AddMeshcatVisualizer(builder, scene_graph, meshcat: Meshcat, *, prefix: str = "visualizer",
                         publish_period: float = 1 / 32) -> MeshcatVisualizer:
    """Adds an illustration-role MeshcatVisualizer under ``/drake/<prefix>``."""
    params = MeshcatVisualizerParams()
    params.prefix = prefix
    params.publish_period = publish_period
    return MeshcatVisualizer.AddToBuilder(builder, scene_graph, meshcat, params)


def plot_series(ax, t, values, *, labels, ylabel: str, styles=None, colors=AXIS_COLORS, **kwargs):
    """Plots the columns of ``values`` (N x k) against ``t`` with a legend and a labelled y axis."""
    values = np.asarray(values).reshape(len(t), -1)
    for k in range(values.shape[1]):
        style = styles[k] if styles else "-"
        ax.plot(t, values[:, k], style, color=colors[k % len(colors)], label=labels[k], **kwargs)
    ax.set_ylabel(ylabel)
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize="small")
    return ax


def figure(nrows: int = 1, ncols: int = 1, *, title: str = "", height_per_row: float = 2.4,
           width: float = 9.0, sharex: bool = True):
    """A figure with ``nrows x ncols`` axes, time on the shared x axis labelled on the bottom row."""
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height_per_row * nrows + 0.6),
                             sharex=sharex, squeeze=False)
    if title:
        fig.suptitle(title)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return fig, axes

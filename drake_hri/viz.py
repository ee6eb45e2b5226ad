"""Meshcat set-up and recording, and matplotlib figures in the style of the thesis' plots.

Any Meshcat server this library starts listens on ``localhost`` only (Drake's ``StartMeshcat()`` binds
every interface). Pass ``host="*"`` (or another address) to :func:`StartMeshcat` to choose otherwise.
"""

from __future__ import annotations

import socket
import typing

import numpy as np
from pydrake.geometry import Cylinder, Meshcat, MeshcatParams, MeshcatVisualizer, MeshcatVisualizerParams, Rgba, Sphere
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_hri.plant import P_W, STATE_SIZE
from drake_hri.sensors import ContactSensorLayout

#: Colours of x, y, z (and roll, pitch, yaw) traces, as in the thesis' figures (red, green, blue).
AXIS_COLORS = ("tab:red", "tab:green", "tab:blue", "tab:orange", "tab:purple", "tab:brown")


def StartMeshcat(host: str = "localhost", port: typing.Optional[int] = None) -> Meshcat:
    """Starts a Meshcat server listening on ``host`` (default: localhost only; ``"*"``: every interface) at
    ``port`` (None: the first free from 7000; 0: any free one).

    Raises ValueError for a port outside {0} and [1024, 65535], a host name that does not resolve (Drake's
    server would wait for it forever) and a server that cannot open its port (Drake's RuntimeError)."""
    if port is not None and not (isinstance(port, int) and (port == 0 or 1024 <= port <= 65535)):
        raise ValueError(f"port = {port!r}: must be 0 (any free port) or in [1024, 65535]")
    if host != "*":
        try:
            socket.getaddrinfo(host, None)
        except (OSError, UnicodeError) as e:
            raise ValueError(f"host = {host!r}: does not resolve ({e}); give this machine's name or address, "
                             "localhost, or '*' for every interface") from None
    params = MeshcatParams(host=host)
    if port is not None:
        params.port = port
    try:
        return Meshcat(params)
    except RuntimeError as e:
        raise ValueError(f"Meshcat on {host}:{'7000 and up' if port is None else port}: {e}") from None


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
    import matplotlib.pyplot as plt  # here, not at import: the CLI's error paths need no plotting
    fig, axes = plt.subplots(nrows, ncols, figsize=(width, height_per_row * nrows + 0.6),
                             sharex=sharex, squeeze=False)
    if title:
        fig.suptitle(title)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    return fig, axes


def save_png(fig, target, dpi: int = 110) -> None:
    """Saves ``fig`` as a PNG into ``target`` (a path or a binary file), cropped to its artists plus
    matplotlib's ``savefig.pad_inches``, the crop of ``bbox_inches="tight"``. The box comes from the artists'
    extents on the canvas' renderer: one draw, where "tight" draws the figure twice."""
    import matplotlib
    get_renderer = getattr(fig.canvas, "get_renderer", None)
    box = ("tight" if get_renderer is None
           else fig.get_tightbbox(get_renderer()).padded(matplotlib.rcParams["savefig.pad_inches"]))
    fig.savefig(target, format="png", dpi=dpi, bbox_inches=box)


# --------------------------------------------------------------------------------------------------
# Meshcat overlay of the sensor ring: the buttons and the estimated interaction force
# --------------------------------------------------------------------------------------------------
_BUTTON_OFF = Rgba(0.55, 0.55, 0.55, 1.0)
_BUTTON_ON = Rgba(0.1, 0.85, 0.1, 1.0)


class InteractionOverlay(LeafSystem):
    """Draws the ring's buttons (green when active) and the estimated interaction force in Meshcat.

    .. pydrake_system::

        name: InteractionOverlay
        input_ports:
        - x
        - buttons
        - F_int_W

    ``x`` (12) thesis state (places the buttons with the body); ``buttons`` (n) SensorRing states;
    ``F_int_W`` (3) estimated interaction force in W [N], drawn as an arrow from the centre of mass,
    ``arrow_m_per_N`` long per newton. Publishes every ``period_s`` (and on ForcedPublish), also into a running
    Meshcat recording.

    Args:
        meshcat: the Meshcat instance.
        layout: the sensors.
        path: Meshcat path of the overlay.
        period_s: publish period [s].
        arrow_m_per_N: arrow length per newton [m/N].
    """

    def __init__(self, meshcat, layout: ContactSensorLayout, *, path: str = "/drake/ch3_overlay",
                 period_s: float = 1 / 32, arrow_m_per_N: float = 0.15):
        super().__init__()
        self._meshcat = meshcat
        self._path = path
        self._scale = arrow_m_per_N
        n = layout.num_sensors
        self.x_input = self.DeclareVectorInputPort("x", STATE_SIZE)
        self.buttons_input = self.DeclareVectorInputPort("buttons", n)
        self.F_int_input = self.DeclareVectorInputPort("F_int_W", 3)
        for i, p in enumerate(layout.positions):
            button = f"{path}/body/s{i + 1}"
            meshcat.SetObject(button, Sphere(0.025), _BUTTON_OFF)
            meshcat.SetTransform(button, RigidTransform(p))
            # A lit button is a green sphere over the grey one, shown by "visible": a recording can animate
            # visibility, not colour (three.js finds no ".color" track on an object: a console error).
            meshcat.SetObject(f"{button}/on", Sphere(0.027), _BUTTON_ON)
            meshcat.SetProperty(f"{button}/on", "visible", False)
        meshcat.SetObject(f"{path}/force/shaft", Cylinder(0.012, 1.0), Rgba(0.9, 0.1, 0.1, 1.0))
        meshcat.SetTransform(f"{path}/force/shaft", RigidTransform([0.0, 0.0, 0.5]))
        self.DeclarePeriodicPublishEvent(period_s, 0.0, self._publish)
        self.DeclareForcedPublishEvent(self._publish)

    def _publish(self, context):
        t = context.get_time()
        x = self.x_input.Eval(context)
        X_WB = RigidTransform(RollPitchYaw(x[3:6]), x[P_W])
        self._meshcat.SetTransform(f"{self._path}/body", X_WB, t)
        for i, on in enumerate(self.buttons_input.Eval(context) > 0.5):
            self._meshcat.SetProperty(f"{self._path}/body/s{i + 1}/on", "visible", bool(on), t)
        F = self.F_int_input.Eval(context)
        length = self._scale * float(np.linalg.norm(F))
        R = RotationMatrix.MakeFromOneVector(F, 2) if length > 1e-6 else RotationMatrix()
        self._meshcat.SetTransform(f"{self._path}/force", RigidTransform(R, x[P_W]), t)
        self._meshcat.SetProperty(f"{self._path}/force", "scale", [1.0, 1.0, max(length, 1e-6)], t)

"""drake_hri: human-UAV physical interaction and fully actuated aerial vehicles in Drake.

A pydrake implementation of Rajappa, *Towards Human-UAV Physical Interaction and Fully Actuated Aerial
Vehicles*: every algorithm of the thesis is a Drake ``LeafSystem``, every experiment a ``Diagram`` run by
Drake's ``Simulator``. See ``docs/architecture.md`` for the map.
"""

__version__ = "0.1.0"

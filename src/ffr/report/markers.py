"""3D scene of the spacecraft at one instant, as plain marker primitives (no ROS).

The plant node converts these to ``visualization_msgs/Marker`` messages (``ffr_ros.markers``), and
``ffr-sim bag markers`` makes the same scene for an old bag; Foxglove and RViz draw them. All
geometry is in the inertial frame N (positions relative to the system origin, m).

What the scene shows (namespaces, so a viewer can switch each on and off):

1. ``hub``: the hub as a box at the hub node, turned by q_BN, with its body axes ``body_axes``
   (x red, y green, z blue);
2. ``reference_axes``: the reference attitude q_RN as faint axes at the hub (the ghost the hub
   should line up with);
3. ``torque``: the torque applied to the hub as an arrow from the hub centre, its length the
   torque over the actuator limit times the axis length (a full-length arrow is saturation);
4. ``panel_nodes``: each appendage as a thin line strip through its beam mesh nodes at true
   scale (these points are the node positions, what a test compares with the plant);
5. ``panels``: the same strip with the elastic deflection exaggerated by ``deflection_scale``
   about the appendage's undeformed (floating-frame) shape, labelled in ``labels`` with the
   factor and the true tip deflection.

Node positions (``AppendageGeometry.node_positions``): the model's interface nodes are the
integrator's own positions; an interior mesh node k of a Craig-Bampton superelement b is
    p_k = x_a + C_b (X_k - X_a + u_k),   u = T_b e_b,
with x_a the frame node's position, C_b the floating frame's axes, X the undeformed mesh in body
axes, T_b the superelement's reduction basis and e_b its local deformations (interface
displacements then modal coordinates; ``ffr.engine.kernels``). At the interface nodes this is
x_j exactly; inside it is the reduced model's own displacement field.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Mapping

import numpy as np

from ffr.errors import InputError
from ffr.geometry.attitude import rotation_matrix

#: Marker primitive kinds (the ``visualization_msgs/Marker`` types they map to).
CUBE, ARROW, LINE_STRIP, LINE_LIST, TEXT = "cube", "arrow", "line_strip", "line_list", "text"

AXIS_COLOURS = ((0.9, 0.15, 0.15), (0.15, 0.75, 0.15), (0.2, 0.35, 0.95))
PANEL_COLOURS = ((1.0, 0.65, 0.0), (0.0, 0.75, 0.85), (0.85, 0.3, 0.85), (0.6, 0.85, 0.2))


@dataclass
class Marker:
    """One drawing primitive of the scene (inertial frame N, SI units, colours RGBA in 0..1).

    ``position``/``orientation`` (scalar-last quaternion) place a ``cube``, ``text`` or the pose
    of the points; ``points`` (n, 3) are the vertices of line strips, line lists and the two
    ends of an arrow; ``colors`` (n, 4) per vertex (optional); ``scale`` as in
    visualization_msgs (cube size; line width in x; arrow shaft, head diameter and head length;
    text height in z).
    """

    ns: str
    id: int
    kind: str
    scale: tuple[float, float, float]
    color: tuple[float, float, float, float]
    position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    orientation: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 0.0, 1.0]))
    points: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    colors: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))
    text: str = ""


@dataclass
class _BodyChain:
    """One superelement on an appendage: its mesh node order (root to tip) and reduction data."""

    body: int
    mesh_order: np.ndarray      # mesh node indices, from the appendage's root end to its tip end
    mesh_nodes: np.ndarray      # (n, 3) undeformed mesh in body axes
    transform: np.ndarray | None  # T_b: reduced vector -> mesh DOFs (6 per mesh node); None: no mesh


class AppendageGeometry:
    """Where the nodes of each appendage are: the beam mesh chain from the hub to each tip.

    Built once from a ``ffr.plant.flexible.FlexiblePlant`` (its model says which node is the hub
    and which are the appendage tips); ``node_positions(sim)`` then gives each appendage's
    points, root to tip, for the simulation's current state.
    """

    def __init__(self, plant: Any) -> None:
        model = plant.model
        self.sim = plant.sim
        system = model.system
        self.hub_node = int(model.hub_node)
        self.chains: dict[str, list[_BodyChain]] = {}
        for name, tip in model.panel_tip_nodes.items():
            self.chains[name] = self._chain(system, int(tip))
        self.hub_half_size = self._hub_half_size()

    def _chain(self, system: Any, tip: int) -> list[_BodyChain]:
        """The bodies from the hub (or the first node shared by two bodies) out to ``tip``."""
        chain: list[_BodyChain] = []
        node, used = tip, set()
        while node != self.hub_node:
            ending = [b for b, body in enumerate(system.bodies)
                      if b not in used and node in (body.nodes[0], body.nodes[-1])]
            if len(ending) != 1:
                break  # a branch point or the end of a chain that does not reach the hub
            b = ending[0]
            used.add(b)
            body = system.bodies[b]
            other = body.nodes[0] if body.nodes[-1] == node else body.nodes[-1]
            chain.append(self._body_chain(system, b, inner=other, outer=node))
            node = other
        if not chain:
            raise InputError(f"appendage tip node {system.nodes[tip].name!r} ends no beam body")
        return chain[::-1]

    def _body_chain(self, system: Any, b: int, inner: int, outer: int) -> _BodyChain:
        body = system.bodies[b]
        if body.mesh is None or body.transform is None:
            return _BodyChain(b, np.array([0, 1]) if body.nodes[0] == inner else np.array([1, 0]), np.zeros((2, 3)),
                              None)
        mesh_nodes = np.asarray(body.mesh.nodes, dtype=float)
        X = mesh_nodes @ body.body_rotation.T  # undeformed mesh in inertial axes at t = 0
        x_inner, x_outer = system.nodes[inner].position, system.nodes[outer].position
        axis = x_outer - x_inner
        # mesh nodes ordered along the beam from the inner end to the outer end
        order = np.argsort((X - x_inner) @ axis)
        return _BodyChain(b, order, mesh_nodes, np.asarray(body.transform, dtype=float))

    def _hub_half_size(self) -> float:
        """Half the hub box's edge: the mean distance from the hub node to the appendage roots."""
        roots = [points[0] for points in self.node_positions().values()]
        hub = self.sim.x[self.hub_node]
        distances = [float(np.linalg.norm(p - hub)) for p in roots]
        distances = [d for d in distances if d > 1e-6]
        if distances:
            return float(np.mean(distances))
        extent = max((float(np.linalg.norm(p[-1] - hub)) for p in self.node_positions().values()), default=1.0)
        return 0.1 * extent if extent > 0 else 0.5

    def node_positions(self, scale: float = 1.0) -> dict[str, np.ndarray]:
        """Appendage name -> (n, 3) node positions in N [m], root to tip, at the current state.

        ``scale`` exaggerates the elastic displacement about the floating frame's undeformed
        shape (1: the true positions; interface nodes other than the frame node move with it).
        """
        return self.positions(scale)[1]

    def positions(self, scale: float) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
        """(true node positions, positions with the displacement times ``scale``), one pass."""
        sim = self.sim
        eb = sim.model.body_arrays
        from ffr.engine.kernels import body_deformation

        true, scaled = {}, {}
        for name, chain in self.chains.items():
            parts_true, parts_scaled = [], []
            for link in chain:
                b = link.body
                nn = int(eb.n_nodes[b])
                a = int(eb.frame[b])
                deformation = body_deformation(sim.x, sim.R, sim.eta, eb.nodes[b], nn, a, eb.X[b], eb.S[b],
                                               eb.modal_offset[b], eb.n_modes[b])
                x_a, C = sim.x[eb.nodes[b][a]], deformation.C
                if link.transform is None:
                    rest = np.array([eb.X[b][0], eb.X[b][nn - 1]]) - eb.X[b][a]
                    u = np.array([deformation.e[0:3], deformation.e[6 * (nn - 1):6 * (nn - 1) + 3]])
                else:
                    rest = link.mesh_nodes - eb.X[b][a]
                    u = (link.transform @ deformation.e).reshape(-1, 6)[:, :3]
                rest, u = rest[link.mesh_order], u[link.mesh_order]
                p_true = x_a + (rest + u) @ C.T
                p_scaled = x_a + (rest + scale * u) @ C.T
                # consecutive bodies share their joint node: keep it once
                parts_true.append(p_true if not parts_true else p_true[1:])
                parts_scaled.append(p_scaled if not parts_scaled else p_scaled[1:])
            true[name], scaled[name] = np.vstack(parts_true), np.vstack(parts_scaled)
        return true, scaled


def _axes(ns: str, position: np.ndarray, c_NB: np.ndarray, length: float, width: float, alpha: float) -> Marker:
    points, colors = [], []
    for i in range(3):
        points += [position, position + length * c_NB[:, i]]
        colors += [(*AXIS_COLOURS[i], alpha)] * 2
    return Marker(ns, 0, LINE_LIST, (width, 0.0, 0.0), (1.0, 1.0, 1.0, alpha), points=np.array(points),
                  colors=np.array(colors))


def scene(t: float, hub_position_N: np.ndarray, q_BN: np.ndarray, q_RN: np.ndarray | None,
          torque_B: np.ndarray, torque_limit: np.ndarray, panels_N: Mapping[str, np.ndarray],
          panels_scaled_N: Mapping[str, np.ndarray], tip_deflection_B: Mapping[str, np.ndarray],
          deflection_scale: float, hub_half_size: float) -> list[Marker]:
    """The markers of one instant (see the module docstring for what each one is).

    Args:
        t: simulated time [s] (shown in the hub's label).
        hub_position_N: hub node position [m]; q_BN: hub attitude (scalar-last).
        q_RN: reference attitude, or None when unknown (no ghost axes then).
        torque_B: torque applied to the hub [N m], body axes; torque_limit: per-axis limit [N m].
        panels_N: appendage -> (n, 3) true node positions; panels_scaled_N: the same, exaggerated.
        tip_deflection_B: appendage -> elastic tip deflection [m] (for the labels).
        deflection_scale: the exaggeration factor of ``panels_scaled_N``.
        hub_half_size: half the hub box's edge [m].
    """
    hub = np.asarray(hub_position_N, dtype=float)
    c_NB = rotation_matrix(np.asarray(q_BN, dtype=float))
    size = 2.0 * hub_half_size
    axis_length = 2.5 * hub_half_size
    width = 0.04 * hub_half_size
    markers = [
        Marker("hub", 0, CUBE, (size, size, size), (0.55, 0.58, 0.62, 0.85), position=hub,
               orientation=np.asarray(q_BN, dtype=float)),
        _axes("body_axes", hub, c_NB, axis_length, width, 1.0),
    ]
    if q_RN is not None and np.all(np.isfinite(q_RN)):
        markers.append(_axes("reference_axes", hub, rotation_matrix(np.asarray(q_RN, dtype=float)),
                             1.15 * axis_length, 0.6 * width, 0.35))
    torque = np.asarray(torque_B, dtype=float)
    limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (3,))
    finite = np.isfinite(limit) & (limit > 0)
    relative = np.where(finite, torque / np.where(finite, limit, 1.0), 0.0)
    tip = hub + axis_length * (c_NB @ relative)
    saturated = bool(np.any(np.abs(relative) >= 1.0 - 1e-9))
    markers.append(Marker("torque", 0, ARROW, (1.5 * width, 3.0 * width, 0.15 * axis_length),
                          (0.95, 0.1, 0.1, 1.0) if saturated else (1.0, 0.85, 0.1, 1.0),
                          points=np.array([hub, tip])))
    markers.append(Marker("labels", 0, TEXT, (0.0, 0.0, 0.5 * hub_half_size), (1.0, 1.0, 1.0, 1.0),
                          position=hub + np.array([0.0, 0.0, 1.6 * hub_half_size]),
                          text=f"t = {t:.2f} s, torque [{', '.join(f'{v:.2f}' for v in torque)}] N m"))
    for i, (name, points) in enumerate(panels_N.items()):
        colour = PANEL_COLOURS[i % len(PANEL_COLOURS)]
        markers.append(Marker("panel_nodes", i, LINE_STRIP, (0.5 * width, 0.0, 0.0), (0.8, 0.8, 0.8, 0.6),
                              points=np.asarray(points, dtype=float)))
        scaled = np.asarray(panels_scaled_N[name], dtype=float)
        markers.append(Marker("panels", i, LINE_STRIP, (1.5 * width, 0.0, 0.0), (*colour, 1.0), points=scaled))
        deflection = np.asarray(tip_deflection_B.get(name, np.full(3, np.nan)), dtype=float)
        markers.append(Marker("labels", i + 1, TEXT, (0.0, 0.0, 0.4 * hub_half_size), (*colour, 1.0),
                              position=scaled[-1] + np.array([0.0, 0.0, 0.5 * hub_half_size]),
                              text=f"{name}: deflection x{deflection_scale:g}, "
                                   f"tip {1e3 * float(np.linalg.norm(deflection)):.1f} mm"))
    return markers


class PlantScene:
    """The scene of a plant's current state: ``markers(t, q_RN, torque_B)``.

    ``plant`` is a ``ffr.plant.flexible.FlexiblePlant`` (appendages drawn) or any plant with
    ``hub_state`` (a rigid plant: hub, axes and torque only).
    """

    def __init__(self, plant: Any, torque_limit: np.ndarray, deflection_scale: float = 10.0) -> None:
        if not (np.isfinite(deflection_scale) and deflection_scale > 0):
            raise InputError(f"deflection_scale = {deflection_scale!r} is not allowed; allowed: a positive number")
        self.plant = plant
        self.torque_limit = np.broadcast_to(np.asarray(torque_limit, dtype=float), (3,)).copy()
        self.deflection_scale = float(deflection_scale)
        self.geometry = AppendageGeometry(plant) if hasattr(plant, "sim") and plant.model.panel_tip_nodes else None

    def hub_position(self) -> np.ndarray:
        if hasattr(self.plant, "sim"):
            return self.plant.sim.x[self.plant.model.hub_node].copy()
        return np.zeros(3)

    def markers(self, q_RN: np.ndarray | None, torque_B: np.ndarray) -> list[Marker]:
        state = self.plant.hub_state()
        panels: dict[str, np.ndarray] = {}
        scaled: dict[str, np.ndarray] = {}
        half = 1.0
        if self.geometry is not None:
            panels, scaled = self.geometry.positions(self.deflection_scale)
            half = self.geometry.hub_half_size
        return scene(state.t, self.hub_position(), state.q_BN, q_RN, torque_B, self.torque_limit, panels, scaled,
                     self.plant.panel_tips(), self.deflection_scale, half)

"""A multibody system in absolute interface coordinates: nodes, superelements, masses, joints, loads.

Bodies are joined by sharing coordinates, never by Lagrange multipliers: a rigid joint is a node
that two bodies both list; a spherical joint is two nodes whose positions are one coordinate
(`share_position`) while their orientations stay independent. Fixed and prescribed coordinates
are removed from the unknowns of the integrator.

Velocity slots: each node has six (inertial velocity, inertial angular velocity); a node that shares
another's position reuses that node's three translation slots; each superelement appends its modal
coordinates.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ffr.engine.beam_element import BeamSection
from ffr.engine.beam_mesh import BeamMesh
from ffr.engine.craig_bampton import reduce_mesh
from ffr.engine.time_functions import TimeFunction
from ffr.engine.model_items import LoadData, MassData, Node, PrescribedData, SuperelementData
from ffr.errors import ModelError

INERTIA_OPTIONS = ("consistent", "lumped")
_COMPONENTS = {"x": 0, "y": 1, "z": 2, "rx": 3, "ry": 4, "rz": 5}


@dataclass
class MultibodySystem:
    """Builder for a flexible multibody model; `compile()` turns it into integrator arrays."""

    inertia: str = "consistent"
    nodes: list[Node] = field(default_factory=list)
    bodies: list[SuperelementData] = field(default_factory=list)
    masses: list[MassData] = field(default_factory=list)
    loads: list[LoadData] = field(default_factory=list)
    prescribed: list[PrescribedData] = field(default_factory=list)
    fixed: set[tuple[int, int]] = field(default_factory=set)
    position_master: dict[int, int] = field(default_factory=dict)
    initial_velocity: dict[int, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.inertia not in INERTIA_OPTIONS:
            raise ModelError(f"inertia={self.inertia!r} is not one of {INERTIA_OPTIONS}")

    # -- nodes and joints -------------------------------------------------------------------
    def node_index(self, node: int | str) -> int:
        if isinstance(node, (int, np.integer)) and not isinstance(node, bool):
            if 0 <= int(node) < len(self.nodes):
                return int(node)
            raise ModelError(f"node index {node} is out of range [0, {len(self.nodes) - 1}]")
        for i, n in enumerate(self.nodes):
            if n.name == node:
                return i
        raise ModelError(f"node {node!r} does not exist; known nodes: {[n.name for n in self.nodes]}")

    def add_node(self, name: str, position, rotation=None) -> int:
        if any(n.name == name for n in self.nodes):
            raise ModelError(f"node name {name!r} is used twice")
        p = np.asarray(position, dtype=float).reshape(3)
        if not np.all(np.isfinite(p)):
            raise ModelError(f"node {name!r}: position {p} must be finite")
        R = np.eye(3) if rotation is None else np.asarray(rotation, dtype=float).reshape(3, 3)
        if not np.allclose(R.T @ R, np.eye(3), atol=1e-9) or np.linalg.det(R) < 0:
            raise ModelError(f"node {name!r}: rotation must be a proper orthogonal 3x3 matrix")
        self.nodes.append(Node(name, p, R))
        return len(self.nodes) - 1

    def share_position(self, node, master) -> None:
        """Spherical joint: `node`'s position is the coordinate of `master` (rotations stay free)."""
        n, m = self.node_index(node), self.node_index(master)
        while m in self.position_master:
            m = self.position_master[m]
        if n == m:
            raise ModelError(f"node {node!r} cannot share its own position")
        if not np.allclose(self.nodes[n].position, self.nodes[m].position, atol=1e-9):
            raise ModelError(f"spherical joint: nodes {node!r} and {master!r} must start at the same position")
        self.position_master[n] = m

    # -- superelements ----------------------------------------------------------------------
    def add_superelement(self, name: str, nodes, K, M, n_modes: int = 0, frame: int = 0,
                         body_rotation=None, damping=(0.0, 0.0), inertia: str | None = None,
                         mesh: BeamMesh | None = None, transform=None, modal_damping: float = 0.0,
                         modal_frequencies_hz=None) -> int:
        """Add a superelement with reduced K, M (body axes) on [6 per interface node, n_modes].

        Structural damping (default none): Rayleigh, D = alpha M + beta K on the local deformations,
        plus, for the kept fixed-interface modes (mass-normalised), modal damping 2 zeta omega_i.
        """
        idx = [self.node_index(v) for v in nodes]
        inertia = self.inertia if inertia is None else inertia
        if inertia not in INERTIA_OPTIONS:
            raise ModelError(f"body {name!r}: inertia={inertia!r} is not one of {INERTIA_OPTIONS}")
        D = 6 * len(idx) + int(n_modes)
        K = np.asarray(K, dtype=float)
        M = np.asarray(M, dtype=float)
        if K.shape != (D, D) or M.shape != (D, D):
            raise ModelError(f"body {name!r}: K and M must be {D}x{D} for {len(idx)} nodes and {n_modes} modes")
        if not 0 <= frame < len(idx):
            raise ModelError(f"body {name!r}: frame node position {frame} is not in [0, {len(idx) - 1}]")
        C0 = np.eye(3) if body_rotation is None else np.asarray(body_rotation, dtype=float)
        alpha, beta = (float(v) for v in damping)
        if alpha < 0 or beta < 0:
            raise ModelError(f"body {name!r}: Rayleigh damping {damping} must be >= 0")
        Dmat = alpha * M + beta * K
        zeta = float(modal_damping)
        if zeta < 0:
            raise ModelError(f"body {name!r}: modal_damping={modal_damping} must be >= 0")
        if zeta > 0 and int(n_modes) > 0:
            if modal_frequencies_hz is None or len(modal_frequencies_hz) != int(n_modes):
                raise ModelError(f"body {name!r}: modal damping needs the {n_modes} modal frequencies")
            base = 6 * len(idx)
            for i, f in enumerate(modal_frequencies_hz):
                Dmat[base + i, base + i] += 2.0 * zeta * 2.0 * np.pi * float(f)
        offset = sum(b.n_modes for b in self.bodies)
        self.bodies.append(SuperelementData(name, idx, int(frame), K, M, int(n_modes), C0, Dmat,
                                            inertia, offset, mesh, transform))
        return len(self.bodies) - 1

    def add_beam_body(self, name: str, nodes, section: BeamSection, elements_per_segment: int = 1,
                      n_modes: int = 0, frame: int = 0, up=(0.0, 0.0, 1.0), damping=(0.0, 0.0),
                      inertia: str | None = None, modal_damping: float = 0.0, rotary_inertia: bool = False,
                      offsets: dict[int, np.ndarray] | None = None) -> int:
        """A beam superelement through the given interface nodes (straight segments between them).

        ``rotary_inertia`` adds the sections' bending rotary inertia rho I to the consistent mass
        (Rayleigh beam; with shear areas, the Timoshenko beam's full mass).

        ``offsets`` ({k: d}) attaches the beam's k-th interface point rigidly to node ``nodes[k]``
        at the offset d (inertial axes at t = 0): the beam starts at x_k + d, and that point moves
        with the node, u = u_k + theta_k x d (a rigid link, no dummy beam). The reduced matrices
        are T^T K T and T^T M T with T = [[I, -hat(d)], [0, I]] on that point's six coordinates;
        the velocity relation v = v_k + w_k x d is exact, so the kinetic energy of rigid motion is
        kept exactly.

        Each segment between consecutive interface nodes is meshed with `elements_per_segment`
        equal beam elements; interior mesh nodes are reduced to `n_modes` fixed-interface modes
        (Craig-Bampton). Body axes are the inertial axes at t = 0.
        """
        idx = [self.node_index(v) for v in nodes]
        if len(idx) < 2:
            raise ModelError(f"beam body {name!r}: needs at least 2 interface nodes, got {len(idx)}")
        if int(elements_per_segment) < 1:
            raise ModelError(f"beam body {name!r}: elements_per_segment={elements_per_segment} must be >= 1")
        nseg = int(elements_per_segment)
        offsets = {int(k): np.asarray(d, dtype=float).reshape(3) for k, d in (offsets or {}).items()}
        for k, d in offsets.items():
            if not 0 <= k < len(idx) or not np.all(np.isfinite(d)):
                raise ModelError(f"beam body {name!r}: offset of interface point {k} must be 3 finite numbers "
                                 f"at a point 0..{len(idx) - 1}")
        if len(set(idx)) != len(idx):
            raise ModelError(f"beam body {name!r}: interface nodes {idx} repeat a node")
        points = [self.nodes[n].position + offsets.get(k, np.zeros(3)) for k, n in enumerate(idx)]
        pts = [points[0]]
        interface = [0]
        for i in range(1, len(idx)):
            a, b = points[i - 1], points[i]
            for s in range(1, nseg + 1):
                pts.append(a + (b - a) * s / nseg)
            interface.append(len(pts) - 1)
        pts = np.array(pts)
        n_el = len(pts) - 1
        elements = np.column_stack([np.arange(n_el), np.arange(1, n_el + 1)])
        mesh = BeamMesh(nodes=pts, elements=elements, sections=section, up=np.asarray(up, dtype=float))
        inertia = self.inertia if inertia is None else inertia
        mass_kind = "consistent" if inertia == "consistent" else "lumped"
        if rotary_inertia and mass_kind != "consistent":
            raise ModelError(f"beam body {name!r}: rotary_inertia needs the consistent mass matrix (inertia: consistent)")
        se = reduce_mesh(mesh, interface, int(n_modes), mass=mass_kind, rotary=bool(rotary_inertia))
        K, M, T = se.K, se.M, se.T
        if offsets:
            link = np.eye(K.shape[0])
            for k, d in offsets.items():
                d_hat = np.array([[0.0, -d[2], d[1]], [d[2], 0.0, -d[0]], [-d[1], d[0], 0.0]])
                link[6 * k:6 * k + 3, 6 * k + 3:6 * k + 6] = -d_hat
            K, M, T = link.T @ K @ link, link.T @ M @ link, T @ link
        return self.add_superelement(name, idx, K, M, n_modes=int(n_modes), frame=frame,
                                     damping=damping, inertia=inertia, mesh=mesh, transform=T,
                                     modal_damping=modal_damping,
                                     modal_frequencies_hz=se.fixed_interface_frequencies_hz)

    # -- masses -----------------------------------------------------------------------------
    def add_point_mass(self, node, mass, name: str = "") -> None:
        """A point mass on a node: a scalar, or per-axis masses (3,) in the node frame (the paper's
        Eq. 23 lumping); per-axis masses turn with the node."""
        n = self.node_index(node)
        m = np.asarray(mass, dtype=float).reshape(-1)
        if m.size == 1:
            m = np.repeat(m, 3)
        if m.size != 3 or np.any(m < 0) or not np.all(np.isfinite(m)):
            raise ModelError(f"point mass on {node!r}: mass {mass!r} must be a scalar or 3 values >= 0")
        Ml = np.zeros((6, 6))
        Ml[:3, :3] = np.diag(m)
        # an isotropic point mass has no quadratic velocity terms; per-axis masses do, and the
        # paper-faithful option drops them (undeformed lumped mass, Eq. 11 assumptions)
        self.masses.append(MassData(name or f"mass@{self.nodes[n].name}", [n], 0, Ml, np.eye(3),
                                    quadratic=self.inertia == "consistent"))

    def add_rigid_body(self, node, mass: float, inertia, name: str = "", offset=(0.0, 0.0, 0.0)) -> None:
        """A rigid body carried by a node: mass, inertia tensor about its centre of mass and the
        centre of mass offset c from the node, both in the node frame.

        With the node's velocity v and angular velocity w in its own frame, the body's kinetic
        energy is 1/2 m |v + w x c|^2 + 1/2 w^T J_c w, so its constant mass matrix on the node's
        velocity slots is [[m I, -m hat(c)], [m hat(c), J_c - m hat(c) hat(c)]] (the second block
        row is the parallel-axis theorem: J about the node = J_c + m (|c|^2 I - c c^T)).
        """
        n = self.node_index(node)
        J = np.asarray(inertia, dtype=float)
        if J.shape == (3,):
            J = np.diag(J)
        if J.shape != (3, 3) or not np.allclose(J, J.T) or np.any(np.linalg.eigvalsh(J) < -1e-12):
            raise ModelError(f"rigid body on {node!r}: inertia must be a symmetric positive semi-definite 3x3")
        if mass < 0:
            raise ModelError(f"rigid body on {node!r}: mass {mass} must be >= 0")
        c = np.asarray(offset, dtype=float).reshape(-1)
        if c.shape != (3,) or not np.all(np.isfinite(c)):
            raise ModelError(f"rigid body on {node!r}: offset {offset!r} must be 3 finite numbers [m]")
        c_hat = np.array([[0.0, -c[2], c[1]], [c[2], 0.0, -c[0]], [-c[1], c[0], 0.0]])
        Ml = np.zeros((6, 6))
        Ml[:3, :3] = mass * np.eye(3)
        Ml[:3, 3:] = -mass * c_hat
        Ml[3:, :3] = mass * c_hat
        Ml[3:, 3:] = J - mass * c_hat @ c_hat
        self.masses.append(MassData(name or f"rigid@{self.nodes[n].name}", [n], 0, Ml, np.eye(3),
                                    quadratic=True))

    # -- constraints ------------------------------------------------------------------------
    def fix(self, node, components="all") -> None:
        """Fix coordinates of a node: 'all', 'translation', 'rotation' or a list like ['x', 'rz']."""
        n = self.node_index(node)
        if components == "all":
            comps = range(6)
        elif components == "translation":
            comps = range(3)
        elif components == "rotation":
            comps = range(3, 6)
        else:
            comps = []
            for c in components:
                if c not in _COMPONENTS:
                    raise ModelError(f"fix on {node!r}: component {c!r} is not one of {list(_COMPONENTS)}")
                comps.append(_COMPONENTS[c])
        for c in comps:
            self.fixed.add((n, int(c)))

    def prescribe_translation(self, node, component: str, function) -> None:
        """x_c(t) = x_c(0) + f(t) for one inertial component of a node's position."""
        n = self.node_index(node)
        if component not in ("x", "y", "z"):
            raise ModelError(f"prescribed translation on {node!r}: component {component!r} is not x, y or z")
        self.prescribed.append(PrescribedData(n, "translation", _COMPONENTS[component], np.zeros(3),
                                              TimeFunction.from_spec(function)))

    def prescribe_rotation(self, node, axis, function) -> None:
        """R(t) = exp(hat(axis f(t))) R(0): rotation about a fixed inertial axis by angle f(t)."""
        n = self.node_index(node)
        a = np.asarray(axis, dtype=float).reshape(3)
        if np.linalg.norm(a) == 0:
            raise ModelError(f"prescribed rotation on {node!r}: axis must be non-zero")
        self.prescribed.append(PrescribedData(n, "rotation", 3, a / np.linalg.norm(a),
                                              TimeFunction.from_spec(function)))

    def set_initial_velocity(self, node, velocity=(0, 0, 0), angular_velocity=(0, 0, 0)) -> None:
        """Initial inertial velocity and inertial angular velocity of a node."""
        n = self.node_index(node)
        self.initial_velocity[n] = np.concatenate([np.asarray(velocity, float).reshape(3),
                                                   np.asarray(angular_velocity, float).reshape(3)])

    # -- loads ------------------------------------------------------------------------------
    def add_load(self, node, force=(0, 0, 0), torque=(0, 0, 0), frame: str = "inertial",
                 function=1.0, window=(-np.inf, np.inf), name: str = "") -> int:
        """Force/torque on a node, in the inertial or node frame, scaled by f(t) inside `window`."""
        n = self.node_index(node)
        if frame not in ("inertial", "node"):
            raise ModelError(f"load on {node!r}: frame={frame!r} is not 'inertial' or 'node'")
        vec = np.concatenate([np.asarray(force, float).reshape(3), np.asarray(torque, float).reshape(3)])
        if not np.all(np.isfinite(vec)):
            raise ModelError(f"load on {node!r}: force/torque {vec} must be finite")
        t0, t1 = float(window[0]), float(window[1])
        if not t1 > t0:
            raise ModelError(f"load on {node!r}: window {window} needs end > start")
        self.loads.append(LoadData(name or f"load{len(self.loads)}", n, vec, frame,
                                   TimeFunction.from_spec(function), (t0, t1)))
        return len(self.loads) - 1

    # -- compile ----------------------------------------------------------------------------
    def compile(self) -> "CompiledModel":
        from ffr.engine.compiled_model import compile_system
        return compile_system(self)

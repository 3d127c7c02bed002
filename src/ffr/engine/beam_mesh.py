"""Mesh of 3D beam elements in a body frame and its assembled stiffness and mass matrices."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ffr.engine.beam_element import (
    BeamSection,
    beam_consistent_mass,
    beam_lumped_mass,
    beam_stiffness,
    element_rotation,
    to_global,
)
from ffr.errors import MeshError

__all__ = ["MeshError", "BeamMesh", "DOF_PER_NODE"]

DOF_PER_NODE = 6



@dataclass
class BeamMesh:
    """Beam elements joining nodes given in a body frame.

    Attributes:
        nodes: (n, 3) node positions in the body frame [m].
        elements: (m, 2) node indices (node 1, node 2) of each element.
        sections: one section for all elements, or a list with one per element.
        up: reference vector fixing each element's local y axis (see
            :func:`ffr.engine.beam_element.element_rotation`): shape (3,) for all elements or (m, 3)
            per element.

    The global DOF vector is ``[ux, uy, uz, rx, ry, rz]`` of node 0, then node 1, and so on,
    all in body-frame axes.
    """

    nodes: np.ndarray
    elements: np.ndarray
    sections: list[BeamSection] | BeamSection
    up: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))

    def __post_init__(self) -> None:
        nodes = np.asarray(self.nodes, dtype=float)
        if nodes.ndim != 2 or nodes.shape[1] != 3 or nodes.shape[0] < 2:
            raise MeshError(f"nodes shape {nodes.shape}: need (n, 3) with n >= 2")
        if not np.all(np.isfinite(nodes)):
            raise MeshError("nodes: all coordinates must be finite")
        raw = np.asarray(self.elements)
        if raw.ndim != 2 or raw.shape[1] != 2 or raw.shape[0] < 1:
            raise MeshError(f"elements shape {raw.shape}: need (m, 2) with m >= 1")
        if not np.issubdtype(raw.dtype, np.integer):
            raise MeshError(f"elements dtype {raw.dtype}: node indices must be integers")
        elements = raw.astype(np.int64)
        n = nodes.shape[0]
        bad = (elements < 0) | (elements >= n)
        if np.any(bad):
            row = int(np.argwhere(bad)[0, 0])
            raise MeshError(
                f"elements[{row}] = {elements[row].tolist()}: node indices must lie in [0, {n - 1}]"
            )
        same = elements[:, 0] == elements[:, 1]
        if np.any(same):
            row = int(np.argmax(same))
            raise MeshError(f"elements[{row}] = {elements[row].tolist()}: an element needs two distinct nodes")
        m = elements.shape[0]
        if isinstance(self.sections, BeamSection):
            sections = [self.sections] * m
        else:
            sections = list(self.sections)
            if len(sections) != m:
                raise MeshError(f"sections: {len(sections)} given for {m} elements; give one or one per element")
            for i, s in enumerate(sections):
                if not isinstance(s, BeamSection):
                    raise MeshError(f"sections[{i}] = {s!r}: must be a BeamSection")
        up = np.asarray(self.up, dtype=float)
        if up.shape not in ((3,), (m, 3)):
            raise MeshError(f"up shape {up.shape}: need (3,) or ({m}, 3)")
        self.nodes = nodes
        self.elements = elements
        self.sections = sections
        self.up = up
        # Rotation checks happen here so a bad 'up' is reported when the mesh is built.
        self._rotations = np.array([self._rotation(e) for e in range(m)])

    def _rotation(self, e: int) -> np.ndarray:
        up = self.up if self.up.ndim == 1 else self.up[e]
        i, j = self.elements[e]
        try:
            return element_rotation(self.nodes[i], self.nodes[j], up)
        except ValueError as exc:
            raise MeshError(f"element {e} (nodes {i}, {j}): {exc}") from None

    @classmethod
    def line(
        cls,
        start: np.ndarray,
        end: np.ndarray,
        n_elements: int,
        section: BeamSection,
        up: np.ndarray = (0.0, 0.0, 1.0),
    ) -> BeamMesh:
        """Straight beam from ``start`` to ``end`` split into ``n_elements`` equal elements.

        Node 0 is at ``start`` and node ``n_elements`` at ``end``.

        Raises:
            MeshError: n_elements is not a positive integer, or the geometry is invalid.
        """
        if isinstance(n_elements, bool) or not isinstance(n_elements, (int, np.integer)) or n_elements < 1:
            raise MeshError(f"n_elements = {n_elements!r}: must be a positive integer")
        a = np.asarray(start, dtype=float).reshape(3)
        b = np.asarray(end, dtype=float).reshape(3)
        s = np.linspace(0.0, 1.0, int(n_elements) + 1)[:, None]
        nodes = a + s * (b - a)
        idx = np.arange(int(n_elements))
        elements = np.column_stack([idx, idx + 1])
        return cls(nodes=nodes, elements=elements, sections=section, up=np.asarray(up, dtype=float))

    @property
    def n_nodes(self) -> int:
        """Number of nodes."""
        return int(self.nodes.shape[0])

    @property
    def n_elements(self) -> int:
        """Number of elements."""
        return int(self.elements.shape[0])

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom, six per node."""
        return DOF_PER_NODE * self.n_nodes

    def node_dofs(self, node: int) -> np.ndarray:
        """Global DOF indices ``[ux, uy, uz, rx, ry, rz]`` of one node."""
        return DOF_PER_NODE * int(node) + np.arange(DOF_PER_NODE)

    def element_lengths(self) -> np.ndarray:
        """(m,) element lengths [m]."""
        d = self.nodes[self.elements[:, 1]] - self.nodes[self.elements[:, 0]]
        return np.linalg.norm(d, axis=1)

    def element_rotations(self) -> np.ndarray:
        """(m, 3, 3) element rotations; columns are the local axes in the body frame."""
        return self._rotations.copy()

    def total_mass(self) -> float:
        """Sum of rho A L over the elements [kg]."""
        lengths = self.element_lengths()
        return float(sum(s.rho * s.A * L for s, L in zip(self.sections, lengths)))

    def _assemble(self, local_blocks: np.ndarray) -> np.ndarray:
        """Rotate (m, 12, 12) local matrices to the body frame and add them into (6n, 6n)."""
        m = self.n_elements
        rot = self._rotations
        blocks = local_blocks.reshape(m, 4, 3, 4, 3)
        body = np.einsum("eia,exayb,ejb->exiyj", rot, blocks, rot).reshape(m, 12, 12)
        dofs = (DOF_PER_NODE * self.elements[:, :, None] + np.arange(DOF_PER_NODE)).reshape(m, 12)
        out = np.zeros((self.n_dof, self.n_dof))
        np.add.at(out, (dofs[:, :, None], dofs[:, None, :]), body)
        # Symmetric by construction; removing round-off asymmetry keeps eigh and Cholesky exact.
        return 0.5 * (out + out.T)

    def stiffness(self) -> np.ndarray:
        """Assembled (6n, 6n) stiffness matrix in the body frame."""
        lengths = self.element_lengths()
        local = np.array([beam_stiffness(s, L) for s, L in zip(self.sections, lengths)])
        return self._assemble(local)

    def mass(self, kind: str = "consistent", rotary: bool = False) -> np.ndarray:
        """Assembled (6n, 6n) mass matrix in the body frame.

        Args:
            kind: "consistent" (:func:`ffr.engine.beam_element.beam_consistent_mass`) or "lumped"
                (:func:`ffr.engine.beam_element.beam_lumped_mass`; still block-diagonal per node
                after rotation, not diagonal, when elements are skewed to the body axes).
            rotary: add bending rotary inertia to the consistent mass.

        Raises:
            MeshError: unknown kind, or rotary requested with the lumped mass.
        """
        lengths = self.element_lengths()
        if kind == "consistent":
            local = np.array([beam_consistent_mass(s, L, rotary=rotary) for s, L in zip(self.sections, lengths)])
        elif kind == "lumped":
            if rotary:
                raise MeshError("rotary = True: only available with kind = 'consistent'")
            local = np.array([beam_lumped_mass(s, L) for s, L in zip(self.sections, lengths)])
        else:
            raise MeshError(f"kind = {kind!r}: must be 'consistent' or 'lumped'")
        return self._assemble(local)

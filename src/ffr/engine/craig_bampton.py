"""Craig-Bampton reduction of a linear FE model to interface DOFs plus fixed-interface modes.

The full DOF vector is split into interface (boundary) DOFs u_b and interior DOFs u_i. The
reduction basis (Craig & Bampton 1968, Ref. 4 of the paper) is

    [u_b]   [ I      0   ] [u_b]
    [u_i] = [ Psi    Phi ] [eta],     Psi = -K_ii^-1 K_ib,

with Psi the static constraint modes (interior response to unit interface displacements) and
Phi the first k fixed-interface normal modes, mass-normalised (Phi^T M_ii Phi = I). The
reduced matrices are K_CB = T^T K T and M_CB = T^T M T; K_CB is block-diagonal,
diag(K_bb + K_bi Psi, Omega^2). These are the M_CB, K_CB of the superelement on which the
elastic potential V = 1/2 e^T K_CB e of the floating-frame formulation acts. k = 0 is
static (Guyan) condensation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from ffr.engine.beam_mesh import DOF_PER_NODE, BeamMesh
from ffr.errors import CraigBamptonError

__all__ = [
    "CraigBamptonError",
    "Superelement",
    "craig_bampton",
    "reduce_mesh",
    "natural_frequencies_hz",
]



@dataclass
class Superelement:
    """Craig-Bampton reduced beam body.

    Attributes:
        K: (nr, nr) reduced stiffness on ``[interface DOFs, eta]``.
        M: (nr, nr) reduced mass on the same coordinates.
        T: (n_full, nr) reduction basis; full DOF vector = T @ reduced vector.
        interface_nodes: mesh node indices of the interface, in the order of the reduced
            coordinates (six DOFs ``[ux, uy, uz, rx, ry, rz]`` each).
        n_modes: number k of kept fixed-interface modes.
        fixed_interface_frequencies_hz: (k,) frequencies of the kept modes [Hz].
    """

    K: np.ndarray
    M: np.ndarray
    T: np.ndarray
    interface_nodes: list[int]
    n_modes: int
    fixed_interface_frequencies_hz: np.ndarray

    @property
    def n_interface_dofs(self) -> int:
        """Number of interface DOFs, six per interface node."""
        return DOF_PER_NODE * len(self.interface_nodes)

    @property
    def n_reduced(self) -> int:
        """Number of reduced coordinates, interface DOFs plus modal coordinates."""
        return int(self.K.shape[0])

    def interface_slice(self, position: int) -> slice:
        """Slice of the reduced vector holding the six DOFs of the interface node at ``position``."""
        if not 0 <= position < len(self.interface_nodes):
            raise CraigBamptonError(
                f"position = {position}: must lie in [0, {len(self.interface_nodes) - 1}]"
            )
        return slice(DOF_PER_NODE * position, DOF_PER_NODE * (position + 1))

    @property
    def modal_slice(self) -> slice:
        """Slice of the reduced vector holding the modal coordinates eta."""
        return slice(self.n_interface_dofs, self.n_reduced)


def _check_square_pair(K: np.ndarray, M: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    k = np.asarray(K, dtype=float)
    m = np.asarray(M, dtype=float)
    if k.ndim != 2 or k.shape[0] != k.shape[1]:
        raise CraigBamptonError(f"K shape {k.shape}: must be square")
    if m.shape != k.shape:
        raise CraigBamptonError(f"M shape {m.shape}: must equal K shape {k.shape}")
    if not (np.all(np.isfinite(k)) and np.all(np.isfinite(m))):
        raise CraigBamptonError("K, M: all entries must be finite")
    return k, m


def _check_dof_list(name: str, dofs: object, n: int) -> np.ndarray:
    idx = np.asarray(dofs)
    if idx.size == 0:
        return np.zeros(0, dtype=np.int64)
    if idx.ndim != 1 or not np.issubdtype(idx.dtype, np.integer):
        raise CraigBamptonError(f"{name} = {np.asarray(dofs).tolist()}: must be a 1-D list of integer DOF indices")
    idx = idx.astype(np.int64)
    bad = (idx < 0) | (idx >= n)
    if np.any(bad):
        raise CraigBamptonError(f"{name} contains {idx[bad].tolist()}: DOF indices must lie in [0, {n - 1}]")
    if np.unique(idx).size != idx.size:
        raise CraigBamptonError(f"{name} = {idx.tolist()}: DOF indices must not repeat")
    return idx


def _check_n_modes(n_modes: object, n_interior: int) -> int:
    if isinstance(n_modes, bool) or not isinstance(n_modes, (int, np.integer)):
        raise CraigBamptonError(f"n_modes = {n_modes!r}: must be an integer >= 0")
    if n_modes < 0 or n_modes > n_interior:
        raise CraigBamptonError(
            f"n_modes = {n_modes}: must lie in [0, {n_interior}] (the number of interior DOFs)"
        )
    return int(n_modes)


def craig_bampton(
    K: np.ndarray, M: np.ndarray, interface_dofs: list[int] | np.ndarray, n_modes: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Craig-Bampton reduction of (K, M) to the given interface DOFs and k fixed-interface modes.

    Args:
        K: (n, n) symmetric stiffness; the interface DOFs must restrain all rigid-body motion
            so that K_ii is positive definite.
        M: (n, n) symmetric positive definite mass.
        interface_dofs: DOF indices kept as physical coordinates, in the order they take in
            the reduced vector.
        n_modes: number k of fixed-interface modes, 0 <= k <= n - len(interface_dofs).

    Returns:
        (K_cb, M_cb, T, freqs_hz): reduced stiffness and mass on ``[u_b, eta]``, the (n, nb + k)
        basis T with u = T @ [u_b, eta], and the k fixed-interface frequencies [Hz], ascending.

    Raises:
        CraigBamptonError: bad shapes or DOF indices, n_modes out of range, or an interface
            that leaves K_ii singular.
    """
    k_full, m_full = _check_square_pair(K, M)
    n = k_full.shape[0]
    b = _check_dof_list("interface_dofs", interface_dofs, n)
    interior_mask = np.ones(n, dtype=bool)
    interior_mask[b] = False
    i = np.flatnonzero(interior_mask)
    n_b, n_i = b.size, i.size
    k_modes = _check_n_modes(n_modes, n_i)

    T = np.zeros((n, n_b + k_modes))
    T[b, np.arange(n_b)] = 1.0
    k_bb_hat = k_full[np.ix_(b, b)].copy()
    eigenvalues = np.zeros(0)
    if n_i > 0:
        k_ii = k_full[np.ix_(i, i)]
        k_ib = k_full[np.ix_(i, b)]
        try:
            factor = scipy.linalg.cho_factor(k_ii)
        except np.linalg.LinAlgError:
            raise CraigBamptonError(
                f"interface_dofs ({n_b} DOFs) do not restrain every rigid-body motion: the "
                "interior stiffness K_ii is singular; clamp at least one full node"
            ) from None
        psi = -scipy.linalg.cho_solve(factor, k_ib)
        T[np.ix_(i, np.arange(n_b))] = psi
        k_bb_hat = k_bb_hat + k_full[np.ix_(b, i)] @ psi
        if k_modes > 0:
            eigenvalues, phi = scipy.linalg.eigh(
                k_ii, m_full[np.ix_(i, i)], subset_by_index=[0, k_modes - 1]
            )
            # eigh normalises generalised eigenvectors to phi^T M_ii phi = I.
            T[np.ix_(i, n_b + np.arange(k_modes))] = phi

    K_cb = np.zeros((n_b + k_modes, n_b + k_modes))
    K_cb[:n_b, :n_b] = 0.5 * (k_bb_hat + k_bb_hat.T)
    K_cb[n_b:, n_b:] = np.diag(eigenvalues)
    M_cb = T.T @ m_full @ T
    M_cb = 0.5 * (M_cb + M_cb.T)
    freqs_hz = np.sqrt(np.clip(eigenvalues, 0.0, None)) / (2.0 * math.pi)
    return K_cb, M_cb, T, freqs_hz


def reduce_mesh(
    mesh: BeamMesh, interface_nodes: list[int], n_modes: int, mass: str = "consistent", rotary: bool = False
) -> Superelement:
    """Craig-Bampton superelement of a beam mesh with whole interface nodes (six DOFs each).

    Args:
        mesh: the body's beam mesh in its body frame.
        interface_nodes: mesh node indices; their order sets the order of the reduced vector.
        n_modes: number k of fixed-interface modes (0 for static condensation).
        mass: "consistent" or "lumped" (see :meth:`BeamMesh.mass`).
        rotary: include the sections' bending rotary inertia (consistent mass only).

    Returns:
        The reduced :class:`Superelement`.

    Raises:
        CraigBamptonError: an interface node index is out of range, not an integer or
            repeated; the interface is empty; or n_modes exceeds the interior DOF count.
    """
    nodes = list(interface_nodes)
    if not nodes:
        raise CraigBamptonError("interface_nodes = []: give at least one node so K_ii is non-singular")
    for node in nodes:
        if isinstance(node, bool) or not isinstance(node, (int, np.integer)):
            raise CraigBamptonError(f"interface node {node!r}: must be an integer node index")
        if not 0 <= node < mesh.n_nodes:
            raise CraigBamptonError(
                f"interface node {node}: must lie in [0, {mesh.n_nodes - 1}] for a mesh of {mesh.n_nodes} nodes"
            )
    if len(set(int(v) for v in nodes)) != len(nodes):
        raise CraigBamptonError(f"interface_nodes = {nodes}: node indices must not repeat")
    n_interior = mesh.n_dof - DOF_PER_NODE * len(nodes)
    _check_n_modes(n_modes, n_interior)
    dofs = np.concatenate([mesh.node_dofs(v) for v in nodes])
    K_cb, M_cb, T, freqs = craig_bampton(mesh.stiffness(), mesh.mass(kind=mass, rotary=rotary), dofs, n_modes)
    return Superelement(
        K=K_cb,
        M=M_cb,
        T=T,
        interface_nodes=[int(v) for v in nodes],
        n_modes=int(n_modes),
        fixed_interface_frequencies_hz=freqs,
    )


def natural_frequencies_hz(
    K: np.ndarray,
    M: np.ndarray,
    fixed_dofs: list[int] | np.ndarray = (),
    drop_rigid: bool = False,
    rigid_tol: float = 1e-10,
) -> np.ndarray:
    """Undamped natural frequencies of K x = omega^2 M x with the given DOFs clamped.

    Args:
        K: (n, n) symmetric stiffness.
        M: (n, n) symmetric positive definite mass.
        fixed_dofs: DOF indices held at zero.
        drop_rigid: remove rigid-body (zero) modes, i.e. eigenvalues below
            ``rigid_tol`` times the largest eigenvalue.
        rigid_tol: relative threshold for ``drop_rigid``.

    Returns:
        Ascending frequencies [Hz]. Round-off negative eigenvalues of rigid modes are
        reported as 0 Hz.

    Raises:
        CraigBamptonError: bad shapes or DOF indices, or no free DOF left.
    """
    k_full, m_full = _check_square_pair(K, M)
    n = k_full.shape[0]
    fixed = _check_dof_list("fixed_dofs", fixed_dofs, n)
    free_mask = np.ones(n, dtype=bool)
    free_mask[fixed] = False
    free = np.flatnonzero(free_mask)
    if free.size == 0:
        raise CraigBamptonError(f"fixed_dofs clamps all {n} DOFs: at least one must stay free")
    eigenvalues = scipy.linalg.eigh(
        k_full[np.ix_(free, free)], m_full[np.ix_(free, free)], eigvals_only=True
    )
    if drop_rigid:
        eigenvalues = eigenvalues[eigenvalues > rigid_tol * max(float(np.max(np.abs(eigenvalues))), 0.0)]
    return np.sort(np.sqrt(np.clip(eigenvalues, 0.0, None)) / (2.0 * math.pi))

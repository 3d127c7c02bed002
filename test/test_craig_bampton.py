"""Craig-Bampton superelements checked against the full beam FE model they reduce."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ffr.engine.beam_element import BeamSection, rigid_body_field
from ffr.engine.beam_mesh import BeamMesh
from ffr.engine.craig_bampton import CraigBamptonError, craig_bampton, natural_frequencies_hz, reduce_mesh

# Tolerances: at most ten times the error measured when they were set (noted beside each), or, where
# that error is round-off, a stated number of eps times the quantity's scale.
EPS = float(np.finfo(float).eps)
SECTION = BeamSection.from_properties(A=6.0e-4, Iy=2.0e-8, Iz=4.5e-8, J=3.0e-8, E=7.0e10, rho=2700.0)
LENGTH = 2.0
START = np.array([0.1, -0.3, 0.2])
END = START + LENGTH * np.array([2.0, -1.0, 2.0]) / 3.0
UP = np.array([0.0, 0.0, 1.0])


def _mesh(n_elements: int = 8) -> BeamMesh:
    return BeamMesh.line(START, END, n_elements, SECTION, up=UP)


def _root_tip(mesh: BeamMesh) -> list[int]:
    return [0, mesh.n_nodes - 1]


def test_guyan_stiffness_is_the_schur_complement() -> None:
    """n_modes = 0: K_cb = K_bb - K_bi K_ii^-1 K_ib (independent dense solve), to round-off:
    measured 2.7 eps of the largest entry, bound 25 eps."""
    mesh = _mesh(6)
    interface = [0, 3, 6]
    se = reduce_mesh(mesh, interface, 0)
    K = mesh.stiffness()
    b = np.concatenate([mesh.node_dofs(v) for v in interface])
    i = np.setdiff1d(np.arange(mesh.n_dof), b)
    schur = K[np.ix_(b, b)] - K[np.ix_(b, i)] @ np.linalg.solve(K[np.ix_(i, i)], K[np.ix_(i, b)])
    assert se.K.shape == (18, 18) and se.T.shape == (mesh.n_dof, 18) and se.n_modes == 0
    assert np.allclose(se.K, schur, rtol=0, atol=25 * EPS * np.abs(schur).max())
    assert se.fixed_interface_frequencies_hz.shape == (0,)


@pytest.mark.parametrize("n_modes", [0, 3, 10])
def test_static_interface_load_gives_exact_full_response(n_modes: int) -> None:
    """Root clamped, arbitrary loads on interface nodes (mid and tip): T @ q reproduces the full
    FE static displacement field at every DOF, whatever k (the constraint modes span the static
    response to interface loads; modal coordinates stay at zero). Round-off of the two solves:
    measured 2.0e-11 of max |u|, bound 1e-10; the modal coordinates are measured exactly 0."""
    mesh = _mesh(8)
    interface = [0, 4, 8]
    se = reduce_mesh(mesh, interface, n_modes)
    rng = np.random.default_rng(11)
    load_b = rng.normal(size=18) * np.repeat([0.0, 1.0, 1.0], 6)
    free_r = np.arange(6, se.n_reduced)
    q = np.zeros(se.n_reduced)
    q[free_r] = np.linalg.solve(se.K[np.ix_(free_r, free_r)], np.concatenate([load_b, np.zeros(n_modes)])[6:])
    K = mesh.stiffness()
    f = np.zeros(mesh.n_dof)
    f[np.concatenate([mesh.node_dofs(v) for v in interface])] = load_b
    u = np.zeros(mesh.n_dof)
    u[6:] = np.linalg.solve(K[6:, 6:], f[6:])
    assert np.allclose(se.T @ q, u, rtol=0, atol=1e-10 * np.abs(u).max())
    assert np.allclose(q[se.modal_slice], 0.0, rtol=0, atol=10 * EPS * np.abs(u).max())


@pytest.mark.parametrize("n_modes", [0, 2, 5])
def test_cantilever_superelement_tip_deflection(n_modes: int) -> None:
    """Superelement on {root, tip} + k modes, root clamped, tip load P along the element's local
    y: tip deflection P L^3 / (3 E Iz) and rotation P L^2/(2 E Iz) (round-off of the solve:
    measured 9.0e-12, bound 5e-11)."""
    mesh = _mesh(10)
    se = reduce_mesh(mesh, _root_tip(mesh), n_modes)
    R = mesh.element_rotations()[0]
    P = 25.0
    f = np.zeros(se.n_reduced)
    f[se.interface_slice(1)][:3] = P * R[:, 1]
    q = np.zeros(se.n_reduced)
    q[6:] = np.linalg.solve(se.K[6:, 6:], f[6:])
    tip = q[se.interface_slice(1)]
    assert tip[:3] @ R[:, 1] == pytest.approx(P * LENGTH**3 / (3 * SECTION.E * SECTION.Iz), rel=5e-11)
    assert tip[3:] @ R[:, 2] == pytest.approx(P * LENGTH**2 / (2 * SECTION.E * SECTION.Iz), rel=5e-11)


@pytest.mark.parametrize("mass", ["consistent", "lumped"])
def test_all_interior_modes_reproduce_full_frequencies(mass: str) -> None:
    """Keeping every interior mode makes T square and invertible: the reduced cantilever
    spectrum equals the full FE spectrum up to the eigensolver's round-off (both mass kinds;
    measured 5.5e-11, bound 3e-10)."""
    mesh = _mesh(5)
    interface = _root_tip(mesh)
    n_interior = mesh.n_dof - 12
    se = reduce_mesh(mesh, interface, n_interior, mass=mass)
    full = natural_frequencies_hz(mesh.stiffness(), mesh.mass(mass), list(range(6)))
    reduced = natural_frequencies_hz(se.K, se.M, list(range(6)))
    assert reduced.shape == full.shape
    assert np.allclose(reduced, full, rtol=3e-10, atol=0)


def test_frequencies_converge_from_above_as_modes_are_added() -> None:
    """Cantilevered superelement ({root, tip}, root clamped), k = 0..20 modes: CB is
    Rayleigh-Ritz on nested subspaces, so each of the first six frequencies is above the full FE
    value (the closest, 1.3e-7 above, is far above round-off) and non-increasing in k (slack 2e-10
    relative for round-off where an added mode changes nothing: measured up to +2.2e-11). With 20
    modes the first six are measured 1.3e-7, 2.5e-7, 4.2e-6, 7.8e-6, 2.7e-5, 4.9e-5 above the
    full model; bounds 1e-6, 2e-6, 2e-5, 5e-5, 1e-4, 1e-4. Guyan alone: measured >= 4.75e-3."""
    mesh = _mesh(12)
    full = natural_frequencies_hz(mesh.stiffness(), mesh.mass(), list(range(6)))[:6]
    history = []
    for k in range(0, 21):
        se = reduce_mesh(mesh, _root_tip(mesh), k)
        history.append(natural_frequencies_hz(se.K, se.M, list(range(6)))[:6])
    history = np.array(history)
    assert np.all(history > full)
    assert np.all(np.diff(history, axis=0) <= 2e-10 * full)
    assert np.all(history[-1] / full - 1 < [1e-6, 2e-6, 2e-5, 5e-5, 1e-4, 1e-4])
    assert np.all(history[0] / full - 1 > 1e-3)  # Guyan alone is visibly stiffer


def test_modal_block_is_mass_normalised_and_decoupled() -> None:
    """Fixed-interface modes: M_eta = I (measured 2 eps, bound 30 eps), K_eta = diag(omega^2)
    (measured 0.7 eps relative, bound 10 eps), K coupling block = 0 (exact), and their frequencies
    equal the full model with all interface DOFs clamped (eigensolver round-off: measured 5.3e-12,
    bound 5e-11)."""
    mesh = _mesh(8)
    k = 6
    se = reduce_mesh(mesh, _root_tip(mesh), k)
    eta = se.modal_slice
    omega = 2 * math.pi * se.fixed_interface_frequencies_hz
    assert np.allclose(se.M[eta, eta], np.eye(k), rtol=0, atol=30 * EPS)
    assert np.allclose(se.K[eta, eta], np.diag(omega**2), rtol=10 * EPS, atol=0)
    assert np.all(se.K[:12, eta] == 0.0)
    clamped = natural_frequencies_hz(mesh.stiffness(), mesh.mass(), list(range(6)) + list(range(mesh.n_dof - 6, mesh.n_dof)))
    assert np.allclose(se.fixed_interface_frequencies_hz, clamped[:k], rtol=5e-11, atol=0)


@pytest.mark.parametrize("n_modes", [0, 4])
def test_reduced_rigid_motion(n_modes: int) -> None:
    """Free superelement keeps exact rigid-body behaviour, up to round-off: a rigid field on the
    interface DOFs (eta = 0) maps through T to the full rigid field (measured 1.8e-13 = 815 eps
    of the field, from the constraint-mode solve; bound 1e-12), produces no force (measured
    0.63 eps |K| |q|, bound 10 eps), K_cb has exactly six eigenvalues below 100 eps |K| (measured
    <= 1.3e-16; the next is 5.7e-6), and a unit rigid translation has u^T M u = total mass
    (measured 135 eps = 3.0e-14, bound 2e-13)."""
    mesh = _mesh(8)
    interface = [0, 3, 8]
    se = reduce_mesh(mesh, interface, n_modes)
    rng = np.random.default_rng(5)
    for _ in range(3):
        v, w = rng.normal(size=3), rng.normal(size=3)
        full = rigid_body_field(mesh.nodes, v, w)
        q = np.concatenate([rigid_body_field(mesh.nodes[interface], v, w), np.zeros(n_modes)])
        assert np.allclose(se.T @ q, full, rtol=0, atol=1e-12 * np.abs(full).max())
        assert np.linalg.norm(se.K @ q) <= 10 * EPS * np.linalg.norm(se.K, 2) * np.linalg.norm(q)
    w = np.linalg.eigvalsh(se.K) / np.linalg.norm(se.K, 2)
    assert np.sum(np.abs(w) < 100 * EPS) == 6
    for axis in np.eye(3):
        q = np.concatenate([rigid_body_field(mesh.nodes[interface], axis, np.zeros(3)), np.zeros(n_modes)])
        assert q @ se.M @ q == pytest.approx(mesh.total_mass(), rel=2e-13)


def test_free_free_frequencies_with_rigid_modes_dropped() -> None:
    """Free-free beam: drop_rigid removes exactly the six (round-off) rigid modes; the first bending pair
    (planes with Iz and Iy) match (4.730041)^2 sqrt(EI/(rho A L^4))/2 pi at 16 elements
    (discretisation error measured 5.2e-6, bound 3e-5)."""
    mesh = _mesh(16)
    K, M = mesh.stiffness(), mesh.mass()
    every = natural_frequencies_hz(K, M)
    elastic = natural_frequencies_hz(K, M, drop_rigid=True)
    assert every.size - elastic.size == 6
    # Rigid eigenvalues are round-off, ~eps * lambda_max; their square roots are measured at most
    # 6.3e-6 of the first elastic frequency here; bound 5e-5 (8x in frequency, 64x in eigenvalue,
    # for round-off that varies with the LAPACK kernel).
    assert np.all(every[:6] < 5e-5 * elastic[0])
    scale = 4.730040745**2 / (2 * math.pi * LENGTH**2) / math.sqrt(SECTION.rho * SECTION.A)
    expected = np.sort([scale * math.sqrt(SECTION.E * SECTION.Iy), scale * math.sqrt(SECTION.E * SECTION.Iz)])
    assert np.allclose(elastic[:2], expected, rtol=3e-5, atol=0)


def test_craig_bampton_on_dof_indices_matches_reduce_mesh() -> None:
    """The DOF-level function with the interface node DOFs gives the same matrices (exact)."""
    mesh = _mesh(6)
    se = reduce_mesh(mesh, [6, 0], 3)
    dofs = np.concatenate([mesh.node_dofs(6), mesh.node_dofs(0)])
    K_cb, M_cb, T, freqs = craig_bampton(mesh.stiffness(), mesh.mass(), dofs, 3)
    assert np.array_equal(K_cb, se.K) and np.array_equal(M_cb, se.M) and np.array_equal(T, se.T)
    assert np.array_equal(freqs, se.fixed_interface_frequencies_hz)
    # Interface order is respected: the first six reduced coordinates are node 6's DOFs.
    assert np.array_equal(T[mesh.node_dofs(6), :6], np.eye(6))


@pytest.mark.parametrize("nodes, match", [([0, 7], "7"), ([-1], "-1"), ([0, 0], "repeat"), ([0.5], "integer"), ([], "at least one")])
def test_bad_interface_nodes_are_rejected(nodes: list, match: str) -> None:
    """Interface node indices must be distinct integers in [0, n-1]; the message names them."""
    with pytest.raises(CraigBamptonError, match=match):
        reduce_mesh(_mesh(6), nodes, 0)


def test_too_many_modes_is_rejected() -> None:
    """n_modes above the interior DOF count (here 42 - 12 = 30) names both numbers."""
    mesh = _mesh(6)
    reduce_mesh(mesh, [0, 6], 30)
    with pytest.raises(CraigBamptonError, match=r"n_modes = 31.*\[0, 30\]"):
        reduce_mesh(mesh, [0, 6], 31)
    with pytest.raises(CraigBamptonError, match="n_modes = -1"):
        reduce_mesh(mesh, [0, 6], -1)


def test_unrestrained_interface_is_rejected() -> None:
    """An interface that leaves rigid motion free (only one translation DOF) makes K_ii
    singular; craig_bampton reports it rather than returning garbage."""
    mesh = _mesh(4)
    with pytest.raises(CraigBamptonError, match="rigid-body"):
        craig_bampton(mesh.stiffness(), mesh.mass(), [0], 0)


def test_single_element_body_is_its_own_superelement() -> None:
    """The paper's one-element-per-body case: both nodes as interface, k = 0, no interior.
    T is the identity and K_cb, M_cb are the element matrices in the body frame (exact)."""
    mesh = BeamMesh.line(START, END, 1, SECTION, up=UP)
    se = reduce_mesh(mesh, [0, 1], 0, mass="lumped")
    assert np.array_equal(se.T, np.eye(12))
    assert np.allclose(se.K, mesh.stiffness(), rtol=0, atol=1e-15 * np.abs(se.K).max())
    assert np.allclose(se.M, mesh.mass("lumped"), rtol=0, atol=1e-15 * np.abs(se.M).max())
    with pytest.raises(CraigBamptonError, match=r"\[0, 0\]"):
        reduce_mesh(mesh, [0, 1], 1)

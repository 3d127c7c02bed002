"""Beam element and mesh matrices checked against closed-form beam theory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ffr.engine.beam_element import (
    BeamSection,
    ElementError,
    SectionError,
    beam_consistent_mass,
    beam_lumped_mass,
    beam_stiffness,
    element_rotation,
    rigid_body_field,
    square_torsion_coefficient,
    to_global,
)
from ffr.engine.beam_mesh import BeamMesh, MeshError
from ffr.engine.craig_bampton import natural_frequencies_hz

# Tolerances: at most ten times the error measured when they were set (noted beside each), or, where
# that error is round-off, a stated number of eps times the quantity's scale.
EPS = float(np.finfo(float).eps)
# Rectangular-like aluminium section with Iz != Iy so the two bending planes differ.
SECTION = BeamSection.from_properties(A=6.0e-4, Iy=2.0e-8, Iz=4.5e-8, J=3.0e-8, E=7.0e10, rho=2700.0)
LENGTH = 2.0
# Roots of cos(bL) cosh(bL) = -1 (clamped-free), to 10 digits.
CANTILEVER_BETA_L = np.array([1.8751040687, 4.6940911330, 7.8547574382])
# A skewed beam axis and up vector, so body-frame assembly is exercised with a full rotation.
SKEW_START = np.array([0.3, -0.2, 0.5])
SKEW_END = SKEW_START + LENGTH * np.array([1.0, 2.0, -2.0]) / 3.0
SKEW_UP = np.array([0.2, 0.1, 1.0])


def _free_family_dofs(mesh: BeamMesh, components: tuple[int, ...], clamped: tuple[int, ...] = (0,)) -> list[int]:
    """DOFs clamped so that only ``components`` of the unclamped nodes move (beam along body x)."""
    keep = {6 * n + c for n in range(mesh.n_nodes) if n not in clamped for c in components}
    return [d for d in range(mesh.n_dof) if d not in keep]


def _cantilever_bending_hz(inertia: float) -> np.ndarray:
    return CANTILEVER_BETA_L**2 * math.sqrt(SECTION.E * inertia / (SECTION.rho * SECTION.A * LENGTH**4)) / (2 * math.pi)


def _tip_response(mesh: BeamMesh, load: np.ndarray) -> np.ndarray:
    """Static DOFs of the last node for a (6,) load there with node 0 clamped."""
    K = mesh.stiffness()
    f = np.zeros(mesh.n_dof)
    f[-6:] = load
    u = np.zeros(mesh.n_dof)
    u[6:] = np.linalg.solve(K[6:, 6:], f[6:])
    return u[-6:]


# --------------------------------------------------------------------------- sections


def test_section_properties_of_square_and_circle() -> None:
    """Closed-form section properties (measured exact: 0 eps; bound 10 eps); square J within 4e-4
    of the tabulated 0.1406 a^4, whose 4 digits round by up to 3.6e-4 (measured 1.6e-4)."""
    a, r, E, nu = 0.03, 0.02, 5.8e10, 0.3
    sq = BeamSection.solid_square(a, E=E, rho=2000.0, poisson=nu)
    assert sq.A == pytest.approx(a * a, rel=10 * EPS)
    assert sq.Iy == pytest.approx(a**4 / 12, rel=10 * EPS) and sq.Iz == pytest.approx(a**4 / 12, rel=10 * EPS)
    assert sq.J == pytest.approx(0.1406 * a**4, rel=4e-4)
    assert sq.G == pytest.approx(E / (2 * (1 + nu)), rel=10 * EPS)
    assert sq.shear_area_y is None and sq.shear_area_z is None
    circ = BeamSection.solid_circle(r, E=E, rho=2000.0, poisson=nu)
    assert circ.A == pytest.approx(math.pi * r * r, rel=10 * EPS)
    assert circ.Iy == pytest.approx(math.pi * r**4 / 4, rel=10 * EPS)
    assert circ.J == pytest.approx(math.pi * r**4 / 2, rel=10 * EPS)
    # The series value is the tabulated 0.1406 (Roark) to its 4 digits (half a unit: 5e-5;
    # measured 2.3e-5).
    assert square_torsion_coefficient() == pytest.approx(0.1406, abs=5e-5)


def test_timoshenko_shear_areas_follow_cowper() -> None:
    """Cowper shear coefficients: rectangle 10(1+nu)/(12+11nu), circle 6(1+nu)/(7+6nu) (measured
    exact, bound 10 eps)."""
    nu = 0.3
    sq = BeamSection.solid_square(0.05, E=2e11, rho=7800.0, poisson=nu, timoshenko=True)
    assert sq.shear_area_y == pytest.approx(10 * (1 + nu) / (12 + 11 * nu) * 0.05**2, rel=10 * EPS)
    circ = BeamSection.solid_circle(0.05, E=2e11, rho=7800.0, poisson=nu, timoshenko=True)
    assert circ.shear_area_z == pytest.approx(6 * (1 + nu) / (7 + 6 * nu) * math.pi * 0.05**2, rel=10 * EPS)


@pytest.mark.parametrize("field", ["E", "G", "A", "Iy", "Iz", "J", "rho", "shear_area_y"])
@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), float("inf")])
def test_section_rejects_non_positive_or_non_finite(field: str, bad: float) -> None:
    """Each property must be positive and finite; the error names the field and value."""
    values = dict(E=1e9, G=4e8, A=1e-4, Iy=1e-9, Iz=1e-9, J=2e-9, rho=1000.0)
    values[field] = bad
    with pytest.raises(SectionError, match=field):
        BeamSection(**values)


@pytest.mark.parametrize("nu", [0.5, -1.0, 0.7, float("nan")])
def test_section_rejects_poisson_out_of_range(nu: float) -> None:
    """Poisson's ratio of an isotropic solid lies in (-1, 0.5)."""
    with pytest.raises(SectionError, match="poisson"):
        BeamSection.solid_square(0.01, E=1e9, rho=1000.0, poisson=nu)


# --------------------------------------------------------------------------- rigid body modes


@pytest.mark.parametrize("timoshenko", [False, True])
def test_element_stiffness_has_six_rigid_modes(timoshenko: bool) -> None:
    """Free-free element: exactly six eigenvalues below 100 eps of the largest (round-off: measured
    at most 1.2e-17), the 7th above 1e-5 (measured 4.87e-5, the smallest elastic one).

    The elastic eigenvalues of this element span 5e-5..1 of the largest, so the gap is wide.
    """
    section = BeamSection.solid_square(0.03, E=5.8e10, rho=2700.0, timoshenko=timoshenko)
    k = beam_stiffness(section, 0.5)
    assert np.allclose(k, k.T, rtol=0, atol=10 * EPS * np.abs(k).max())  # measured exactly symmetric
    w = np.linalg.eigvalsh(k) / np.abs(np.linalg.eigvalsh(k)).max()
    assert np.sum(np.abs(w) < 100 * EPS) == 6
    assert w[6] > 1e-5
    assert w.min() > -100 * EPS


@pytest.mark.parametrize("timoshenko", [False, True])
def test_rigid_motion_produces_no_force_on_rotated_element(timoshenko: bool) -> None:
    """K_global @ (v + w x x, w) = 0 for any rigid field: |K u| <= 10 eps |K| |u| (round-off;
    measured 0.36 eps). A unit stretch gives |K u| = |K| / sqrt(2) (it loads the axial eigenvalue)."""
    section = BeamSection.solid_square(0.03, E=5.8e10, rho=2700.0, timoshenko=timoshenko)
    R = element_rotation(SKEW_START, SKEW_END, SKEW_UP)
    k_body = to_global(beam_stiffness(section, LENGTH), R)
    nodes = np.array([SKEW_START, SKEW_END])
    rng = np.random.default_rng(7)
    for _ in range(6):
        u = rigid_body_field(nodes, rng.normal(size=3), rng.normal(size=3))
        assert np.linalg.norm(k_body @ u) <= 10 * EPS * np.linalg.norm(k_body, 2) * np.linalg.norm(u)
    # A deformation, by contrast, is resisted (measured 0.707 |K|).
    stretch = np.zeros(12)
    stretch[6:9] = R[:, 0]
    assert np.linalg.norm(k_body @ stretch) > 0.5 * np.linalg.norm(k_body, 2)


def test_to_global_is_an_orthogonal_similarity() -> None:
    """Rotating keeps the spectrum (round-off: measured 3.2 eps of the largest eigenvalue, bound 30 eps)
    and identity rotation changes nothing (exact)."""
    k = beam_stiffness(SECTION, LENGTH)
    assert np.array_equal(to_global(k, np.eye(3)), k)
    R = element_rotation(SKEW_START, SKEW_END, SKEW_UP)
    kg = to_global(k, R)
    scale = np.abs(np.linalg.eigvalsh(k)).max()
    assert np.allclose(np.linalg.eigvalsh(kg), np.linalg.eigvalsh(k), rtol=0, atol=30 * EPS * scale)


def test_assembled_free_mesh_has_six_rigid_modes() -> None:
    """A skewed, free 6-element mesh: rigid fields give |K u| <= 10 eps |K| |u| (measured 0.18 eps);
    6 eigenvalues below 100 eps |K| (round-off, measured <= 1.2e-16; the next is 1e-6)."""
    mesh = BeamMesh.line(SKEW_START, SKEW_END, 6, SECTION, up=SKEW_UP)
    K = mesh.stiffness()
    rng = np.random.default_rng(3)
    for _ in range(4):
        u = rigid_body_field(mesh.nodes, rng.normal(size=3), rng.normal(size=3), about=rng.normal(size=3))
        assert np.linalg.norm(K @ u) <= 10 * EPS * np.linalg.norm(K, 2) * np.linalg.norm(u)
    w = np.linalg.eigvalsh(K) / np.linalg.norm(K, 2)
    assert np.sum(np.abs(w) < 100 * EPS) == 6


# --------------------------------------------------------------------------- element rotation


def test_element_rotation_axes() -> None:
    """Columns are right-handed orthonormal (round-off: measured <= 1 eps, bound 10 eps), e_x along
    the element, e_y toward up."""
    R = element_rotation(SKEW_START, SKEW_END, SKEW_UP)
    assert np.allclose(R.T @ R, np.eye(3), rtol=0, atol=10 * EPS)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=10 * EPS)
    axis = (SKEW_END - SKEW_START) / np.linalg.norm(SKEW_END - SKEW_START)
    assert np.allclose(R[:, 0], axis, rtol=0, atol=10 * EPS)
    assert R[:, 1] @ SKEW_UP > 0.0
    assert abs(R[:, 2] @ SKEW_UP) < 10 * EPS
    # Documented convention for a beam along x with up = z: local y = z, local z = -y (exact).
    assert np.allclose(element_rotation([0, 0, 0], [2, 0, 0], [0, 0, 1]), [[1, 0, 0], [0, 0, -1], [0, 1, 0]],
                       rtol=0, atol=10 * EPS)


def test_element_rotation_rejects_parallel_up_and_zero_length() -> None:
    """An up vector along the element, or coincident nodes, cannot orient an element."""
    with pytest.raises(ElementError, match="parallel"):
        element_rotation([0, 0, 0], [1, 1, 0], [2, 2, 0])
    with pytest.raises(ElementError, match="coincide"):
        element_rotation([1, 2, 3], [1, 2, 3], [0, 0, 1])
    with pytest.raises(MeshError, match="parallel"):
        BeamMesh.line([0, 0, 0], [0, 0, 1], 2, SECTION, up=[0, 0, 1])


def test_mesh_rejects_bad_element_indices() -> None:
    """Element node indices must exist and differ; the error names the offending row."""
    nodes = np.array([[0.0, 0, 0], [1.0, 0, 0]])
    with pytest.raises(MeshError, match=r"elements\[0\]"):
        BeamMesh(nodes, np.array([[0, 2]]), SECTION, up=np.array([0.0, 0.0, 1.0]))
    with pytest.raises(MeshError, match="distinct"):
        BeamMesh(nodes, np.array([[1, 1]]), SECTION, up=np.array([0.0, 0.0, 1.0]))
    with pytest.raises(MeshError, match="sections"):
        BeamMesh(nodes, np.array([[0, 1]]), [SECTION, SECTION], up=np.array([0.0, 0.0, 1.0]))


# --------------------------------------------------------------------------- statics


@pytest.mark.parametrize("n_elements", [1, 5])
def test_cantilever_statics_are_exact(n_elements: int) -> None:
    """Skewed cantilever, tip loads in local axes: Euler-Bernoulli is exact for end loads.

    Tip deflection P L^3/(3EI) and rotation P L^2/(2EI) in both planes (ry = -duz/dx), twist
    T L/(GJ), axial N L/(EA). The error is round-off of the solve, worst on the skewed 5-element
    mesh: measured 1.4e-12 (local-y plane, and the cross-coupling 1.0e-12), 6.7e-12 (local-z
    plane), 7.7e-15 (twist), 3.3e-16 (axial); bounds 1e-11, 5e-11 and 5e-14 (~225 eps).
    """
    mesh = BeamMesh.line(SKEW_START, SKEW_END, n_elements, SECTION, up=SKEW_UP)
    R = mesh.element_rotations()[0]
    e_x, e_y, e_z = R.T
    s, L, P = SECTION, LENGTH, 10.0
    zero = np.zeros(3)

    u = _tip_response(mesh, np.concatenate([P * e_y, zero]))
    assert u[:3] @ e_y == pytest.approx(P * L**3 / (3 * s.E * s.Iz), rel=1e-11)
    assert u[3:] @ e_z == pytest.approx(P * L**2 / (2 * s.E * s.Iz), rel=1e-11)
    assert abs(u[:3] @ e_z) < 1e-11 * abs(u[:3] @ e_y)

    u = _tip_response(mesh, np.concatenate([P * e_z, zero]))
    assert u[:3] @ e_z == pytest.approx(P * L**3 / (3 * s.E * s.Iy), rel=5e-11)
    assert u[3:] @ e_y == pytest.approx(-P * L**2 / (2 * s.E * s.Iy), rel=5e-11)

    u = _tip_response(mesh, np.concatenate([zero, P * e_x]))
    assert u[3:] @ e_x == pytest.approx(P * L / (s.G * s.J), rel=5e-14)

    u = _tip_response(mesh, np.concatenate([P * e_x, zero]))
    assert u[:3] @ e_x == pytest.approx(P * L / (s.E * s.A), rel=5e-14)


@pytest.mark.parametrize("n_elements", [1, 4])
def test_timoshenko_tip_deflection_includes_shear(n_elements: int) -> None:
    """Thick cantilever (L/h = 4): tip deflection P L^3/(3EI) + P L/(G A_s), exact up to round-off
    (measured 1.0e-14 at 4 elements, 1.3e-16 at 1; bound 1e-13).

    The shear term is about 4.5% of the total here, so Euler-Bernoulli would fail this test.
    """
    section = BeamSection.solid_square(0.1, E=2.1e11, rho=7800.0, poisson=0.3, timoshenko=True)
    L, P = 0.4, 1000.0
    mesh = BeamMesh.line([0, 0, 0], [L, 0, 0], n_elements, section, up=[0, 1, 0])
    for load_dir, area in ((1, section.shear_area_y), (2, section.shear_area_z)):
        load = np.zeros(6)
        load[load_dir] = P
        u = _tip_response(mesh, load)
        expected = P * L**3 / (3 * section.E * section.Iz) + P * L / (section.G * area)
        assert u[load_dir] == pytest.approx(expected, rel=1e-13)
        assert P * L / (section.G * area) > 0.03 * expected


# --------------------------------------------------------------------------- frequencies


def test_cantilever_bending_frequencies_both_planes() -> None:
    """Euler-Bernoulli cantilever with Iz = 2.25 Iy, consistent mass, 10 elements.

    First three bending frequencies of each plane against (beta_n L)^2 sqrt(EI/(rho A L^4)) / 2 pi:
    discretisation error measured 8.6e-7, 3.3e-5, 2.5e-4, bounds 5e-6, 2e-4, 1.5e-3 (~6x). The 3D
    spectrum is the union of the four decoupled families (axial, torsion, two bending planes) up to
    the eigensolver's round-off (measured 4.5e-11, bound 3e-10).
    """
    mesh = BeamMesh.line([0, 0, 0], [LENGTH, 0, 0], 10, SECTION, up=[0, 1, 0])
    K, M = mesh.stiffness(), mesh.mass("consistent")
    families = {c: natural_frequencies_hz(K, M, _free_family_dofs(mesh, c)) for c in [(0,), (3,), (1, 5), (2, 4)]}
    full = natural_frequencies_hz(K, M, list(range(6)))
    assert np.allclose(np.sort(np.concatenate(list(families.values()))), full, rtol=3e-10, atol=0)
    for comps, inertia in (((1, 5), SECTION.Iz), ((2, 4), SECTION.Iy)):
        exact = _cantilever_bending_hz(inertia)
        assert np.all(np.abs(families[comps][:3] / exact - 1) < [5e-6, 2e-4, 1.5e-3])


@pytest.mark.parametrize("plane, inertia", [((1, 5), SECTION.Iz), ((2, 4), SECTION.Iy)])
def test_cantilever_bending_converges_monotonically_from_above(plane: tuple[int, int], inertia: float) -> None:
    """Consistent mass is Rayleigh-Ritz on nested meshes (2, 4, 8, 16 elements).

    So each of the first three errors is positive (the smallest, 1.3e-7, is far above the
    eigensolver's round-off) and strictly decreasing, at the O(h^4) rate of cubic elements: the
    order between 8 and 16 elements is measured 3.99, 3.97, 3.94 and must lie within 4 +/- 0.2
    (order 2 or 3 fails). At 16 elements the errors are measured 1.3e-7, 5.1e-6, 4.0e-5; bounds
    1e-6, 4e-5, 3e-4.
    """
    exact = _cantilever_bending_hz(inertia)
    errors = []
    for n in (2, 4, 8, 16):
        mesh = BeamMesh.line([0, 0, 0], [LENGTH, 0, 0], n, SECTION, up=[0, 1, 0])
        f = natural_frequencies_hz(mesh.stiffness(), mesh.mass(), _free_family_dofs(mesh, plane))
        errors.append(f[:3] / exact - 1)
    errors = np.array(errors)
    assert np.all(errors > 0)
    assert np.all(np.diff(errors, axis=0) < 0)
    assert np.all(np.abs(np.log2(errors[-2] / errors[-1]) - 4.0) < 0.2)
    assert np.all(errors[-1] < [1e-6, 4e-5, 3e-4])


def test_cantilever_lumped_mass_converges() -> None:
    """Lumped (HRZ) mass: errors fall monotonically over 4, 8, 16, 32 elements at O(h^2) (order
    between 16 and 32 elements measured 2.00, 1.99, 1.98; band 2 +/- 0.1 rejects the O(h^4) of
    consistent mass) and are below 5e-3 at 32 elements (measured 5.1e-4, 2.0e-3, 3.5e-3)."""
    exact = _cantilever_bending_hz(SECTION.Iz)
    errors = []
    for n in (4, 8, 16, 32):
        mesh = BeamMesh.line([0, 0, 0], [LENGTH, 0, 0], n, SECTION, up=[0, 1, 0])
        f = natural_frequencies_hz(mesh.stiffness(), mesh.mass("lumped"), _free_family_dofs(mesh, (1, 5)))
        errors.append(np.abs(f[:3] / exact - 1))
    errors = np.array(errors)
    assert np.all(np.diff(errors, axis=0) < 0)
    assert np.all(np.abs(np.log2(errors[-2] / errors[-1]) - 2.0) < 0.1)
    assert np.all(errors[-1] < 5e-3)


@pytest.mark.parametrize("component", ["axial", "torsion"])
def test_clamped_free_rod_frequencies_converge(component: str) -> None:
    """Axial (sqrt(E/rho)) and torsional (sqrt(GJ/(rho Ip))) rods: f_n = (2n-1) c / (4L).

    Linear elements with consistent mass converge from above: errors positive, strictly
    decreasing over 4..32 elements at O(h^2) (order between 16 and 32 elements measured 2.000,
    2.001, 2.003; band 2 +/- 0.05). At 32 elements the errors are measured 1.0e-4, 9.0e-4, 2.5e-3
    (the O(h^2) estimate (k h)^2 / 24), bounds 5e-4, 5e-3, 5e-3.
    """
    s = SECTION
    c = math.sqrt(s.E / s.rho) if component == "axial" else math.sqrt(s.G * s.J / (s.rho * s.polar_moment))
    dof = 0 if component == "axial" else 3
    exact = (2 * np.arange(1, 4) - 1) * c / (4 * LENGTH)
    errors = []
    for n in (4, 8, 16, 32):
        mesh = BeamMesh.line([0, 0, 0], [LENGTH, 0, 0], n, s, up=[0, 1, 0])
        f = natural_frequencies_hz(mesh.stiffness(), mesh.mass(), _free_family_dofs(mesh, (dof,)))
        errors.append(f[:3] / exact - 1)
    errors = np.array(errors)
    assert np.all(errors > 0)
    assert np.all(np.diff(errors, axis=0) < 0)
    assert np.all(np.abs(np.log2(errors[-2] / errors[-1]) - 2.0) < 0.05)
    assert np.all(errors[-1] < [5e-4, 5e-3, 5e-3])


def _timoshenko_simply_supported_hz(section: BeamSection, L: float, n_modes: int) -> np.ndarray:
    """Lower (bending) root of the Timoshenko dispersion relation for w ~ sin(k x), k = n pi/L."""
    s = section
    ks = s.G * s.shear_area_y
    out = []
    for n in range(1, n_modes + 1):
        k = n * math.pi / L
        a = s.rho * s.A * s.rho * s.Iz
        b = -(s.rho * s.A * (s.E * s.Iz * k * k + ks) + s.rho * s.Iz * ks * k * k)
        c = ks * s.E * s.Iz * k**4
        omega2 = (-b - math.sqrt(b * b - 4 * a * c)) / (2 * a)
        out.append(math.sqrt(omega2) / (2 * math.pi))
    return np.array(out)


def test_timoshenko_simply_supported_frequencies() -> None:
    """Thick (L/h = 5) simply supported beam with shear and rotary inertia, 12/24/48 elements.

    The first three frequencies approach the Timoshenko dispersion relation from above,
    monotonically; at 48 elements the errors are measured 1.6e-5, 1.8e-4, 6.6e-4 (bounds 1e-4,
    1e-3, 1e-3). The interdependent element has piecewise-constant shear strain, so dynamic errors
    fall as O(h^2) rather than the O(h^4) of Euler-Bernoulli: the ratio per halving is measured
    4.005-4.030 and must lie within 4 +/- 0.15 (the former one-sided > 3.5 accepted O(h^4)).
    Euler-Bernoulli theory is >= 3% off for these modes, so the test separates the theories.
    """
    section = BeamSection.solid_square(0.1, E=2.1e11, rho=7800.0, poisson=0.3, timoshenko=True)
    L = 0.5
    exact = _timoshenko_simply_supported_hz(section, L, 3)
    errors = []
    for n in (12, 24, 48):
        mesh = BeamMesh.line([0, 0, 0], [L, 0, 0], n, section, up=[0, 1, 0])
        last = mesh.n_nodes - 1
        keep = {6 * j + 5 for j in range(mesh.n_nodes)} | {6 * j + 1 for j in range(1, last)}
        fixed = [d for d in range(mesh.n_dof) if d not in keep]
        f = natural_frequencies_hz(mesh.stiffness(), mesh.mass("consistent", rotary=True), fixed)[:3]
        errors.append(f / exact - 1)
    errors = np.array(errors)
    assert np.all(errors > 0)
    assert np.all(np.abs(errors[:-1] / errors[1:] - 4.0) < 0.15)
    assert np.all(errors[-1] < [1e-4, 1e-3, 1e-3])
    euler = (np.arange(1, 4) * math.pi / L) ** 2 * math.sqrt(section.E * section.Iz / (section.rho * section.A)) / (2 * math.pi)
    assert np.all(euler / exact - 1 > 0.03)


def test_timoshenko_matrices_match_integrated_shape_functions() -> None:
    """Local x-y bending blocks equal Gauss-integrated energies of the interdependent fields.

    Independent derivation: w cubic, theta = w' - gamma with constant shear strain gamma fixed
    by moment equilibrium (EI theta'' + G A_s gamma = 0). Stiffness = int EI theta'^2 +
    G A_s gamma^2, mass = int rho A w^2 + rho Iz theta^2 (8-point Gauss is exact for these
    polynomials). Agreement to round-off: measured 0.1 eps (K) and 3.2 eps (M) of the largest
    entry, bound 30 eps.
    """
    section = BeamSection.from_properties(A=2e-3, Iy=3e-7, Iz=6e-7, J=5e-7, E=7e10, rho=2700.0,
                                          shear_area_y=1.6e-3, shear_area_z=1.5e-3)
    L = 0.12
    EI, ks = section.E * section.Iz, section.G * section.shear_area_y
    c = 6 * EI / ks

    def w_basis(x: float) -> np.ndarray:
        return np.array([1.0, x, x * x, x**3])

    def theta_basis(x: float) -> np.ndarray:
        return np.array([0.0, 1.0, 2 * x, 3 * x * x + c])

    nodal = np.linalg.inv(np.array([w_basis(0.0), theta_basis(0.0), w_basis(L), theta_basis(L)]))
    g, wg = np.polynomial.legendre.leggauss(8)
    K = np.zeros((4, 4))
    M = np.zeros((4, 4))
    for x, wt in zip((g + 1) * L / 2, wg * L / 2):
        n_w, n_t = w_basis(x) @ nodal, theta_basis(x) @ nodal
        n_curv = np.array([0.0, 0.0, 2.0, 6 * x]) @ nodal
        n_shear = np.array([0.0, 1.0, 2 * x, 3 * x * x]) @ nodal - n_t
        K += wt * (EI * np.outer(n_curv, n_curv) + ks * np.outer(n_shear, n_shear))
        M += wt * (section.rho * section.A * np.outer(n_w, n_w) + section.rho * section.Iz * np.outer(n_t, n_t))
    plane = np.array([1, 5, 7, 11])
    k_el = beam_stiffness(section, L)[np.ix_(plane, plane)]
    m_el = beam_consistent_mass(section, L, rotary=True)[np.ix_(plane, plane)]
    assert np.allclose(k_el, K, rtol=0, atol=30 * EPS * np.abs(K).max())
    assert np.allclose(m_el, M, rtol=0, atol=30 * EPS * np.abs(M).max())
    assert 12 * EI / (ks * L * L) > 0.5  # shear parameter large enough to matter


# --------------------------------------------------------------------------- mass


ELEMENT_MASSES = {
    "consistent": lambda s, L: beam_consistent_mass(s, L),
    "consistent_rotary": lambda s, L: beam_consistent_mass(s, L, rotary=True),
    "lumped": beam_lumped_mass,
}


@pytest.mark.parametrize("kind", list(ELEMENT_MASSES))
@pytest.mark.parametrize("timoshenko", [False, True])
def test_element_mass_rigid_translation_and_spin(kind: str, timoshenko: bool) -> None:
    """Rotated element: u^T M u = rho A L for a unit rigid translation along any body axis and
    rho Ip L for a unit spin about the element axis, exact up to round-off: measured 1.9 eps
    (translation, bound 10 eps) and 122 eps (spin: the small polar term is left after the
    cancellation of the large translational ones; bound 2e-13 = 900 eps)."""
    section = BeamSection.solid_square(0.04, E=7e10, rho=2700.0, timoshenko=timoshenko)
    R = element_rotation(SKEW_START, SKEW_END, SKEW_UP)
    M = to_global(ELEMENT_MASSES[kind](section, LENGTH), R)
    nodes = np.array([SKEW_START, SKEW_END])
    m = section.rho * section.A * LENGTH
    for axis in np.eye(3):
        u = rigid_body_field(nodes, axis, np.zeros(3))
        assert u @ M @ u == pytest.approx(m, rel=10 * EPS)
    spin = rigid_body_field(nodes, np.zeros(3), R[:, 0], about=SKEW_START)
    assert spin @ M @ spin == pytest.approx(section.rho * section.polar_moment * LENGTH, rel=2e-13)


@pytest.mark.parametrize("timoshenko", [False, True])
@pytest.mark.parametrize("rotary", [False, True])
def test_consistent_mass_rigid_rotation_inertia(timoshenko: bool, rotary: bool) -> None:
    """The interpolation contains rigid rotation, so spinning about a transverse axis through
    the midpoint gives rho A L^3 / 12 (+ rho I L with rotary inertia), exact up to round-off
    (measured 2.4 eps, bound 20 eps)."""
    section = BeamSection.from_properties(A=1e-3, Iy=2e-7, Iz=5e-7, J=4e-7, E=7e10, rho=2700.0,
                                          shear_area_y=8e-4 if timoshenko else None,
                                          shear_area_z=7e-4 if timoshenko else None)
    L = 0.7
    M = beam_consistent_mass(section, L, rotary=rotary)
    nodes = np.array([[0.0, 0, 0], [L, 0, 0]])
    for axis, inertia in (([0.0, 0, 1], section.Iz), ([0.0, 1, 0], section.Iy)):
        u = rigid_body_field(nodes, np.zeros(3), np.array(axis), about=[L / 2, 0, 0])
        expected = section.rho * section.A * L**3 / 12 + (section.rho * inertia * L if rotary else 0.0)
        assert u @ M @ u == pytest.approx(expected, rel=20 * EPS)


def test_lumped_mass_values() -> None:
    """Lumped mass is diagonal with m/2, rho Ip L/2 and the HRZ m L^2/78 per node (measured exact,
    bound 10 eps)."""
    M = beam_lumped_mass(SECTION, LENGTH)
    m = SECTION.rho * SECTION.A * LENGTH
    assert np.array_equal(M, np.diag(np.diag(M)))
    node = [m / 2] * 3 + [SECTION.rho * SECTION.polar_moment * LENGTH / 2] + [m * LENGTH**2 / 78] * 2
    assert np.allclose(np.diag(M), node * 2, rtol=10 * EPS, atol=0)


@pytest.mark.parametrize("kind", ["consistent", "lumped"])
def test_mesh_total_mass(kind: str) -> None:
    """Skewed 7-element mesh with two alternating sections: u^T M u = sum rho A L for unit
    rigid translation along each body axis, matching total_mass() (round-off: measured 0.76 eps,
    bound 10 eps; the matrix is measured exactly symmetric)."""
    other = BeamSection.solid_circle(0.02, E=7e10, rho=2700.0)
    sections = [SECTION if e % 2 else other for e in range(7)]
    base = BeamMesh.line(SKEW_START, SKEW_END, 7, SECTION, up=SKEW_UP)
    mesh = BeamMesh(base.nodes, base.elements, sections, up=SKEW_UP)
    h = LENGTH / 7
    expected = sum(s.rho * s.A * h for s in sections)
    assert mesh.total_mass() == pytest.approx(expected, rel=10 * EPS)
    M = mesh.mass(kind)
    assert np.allclose(M, M.T, rtol=0, atol=10 * EPS * np.abs(M).max())
    assert np.all(np.linalg.eigvalsh(M) > 0)
    for axis in np.eye(3):
        u = rigid_body_field(mesh.nodes, axis, np.zeros(3))
        assert u @ M @ u == pytest.approx(expected, rel=10 * EPS)


def test_mesh_mass_rejects_unknown_kind() -> None:
    """Only 'consistent' and 'lumped' exist; the error names the given value."""
    mesh = BeamMesh.line([0, 0, 0], [1, 0, 0], 2, SECTION, up=[0, 1, 0])
    with pytest.raises(MeshError, match="diagonal"):
        mesh.mass("diagonal")

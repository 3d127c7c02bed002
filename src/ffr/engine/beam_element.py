"""Linear two-node 3D beam element: section properties, local stiffness and mass, rotation.

The element lies along its local x axis from node 1 to node 2. Each node carries six degrees
of freedom in the order ``[ux, uy, uz, rx, ry, rz]``; the element vector is node 1 then node 2.
Rotations are small rotation vectors about the local axes, so in the x-y plane
``rz = d(uy)/dx`` and in the x-z plane ``ry = -d(uz)/dx`` (right-hand rule). Bending in the
x-y plane uses ``Iz``, bending in the x-z plane uses ``Iy``.

Without shear areas the element is Euler-Bernoulli (cubic Hermite bending, linear axial and
torsion). With shear areas it is the Timoshenko element with interdependent interpolation
(Przemieniecki 1968; Friedman & Kosmatka 1993), whose stiffness is exact for end-loaded
beams. The superelement of the floating-frame engine (Craig-Bampton, Ref. 4 of the paper)
is assembled from these matrices.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from ffr.errors import ElementError, SectionError

__all__ = [
    "SectionError",
    "ElementError",
    "BeamSection",
    "square_torsion_coefficient",
    "beam_stiffness",
    "beam_consistent_mass",
    "beam_lumped_mass",
    "element_rotation",
    "to_global",
    "rigid_body_field",
]




def _check_positive(name: str, value: float) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise SectionError(f"{name} = {value!r}: must be a positive finite number") from None
    if not math.isfinite(number) or number <= 0.0:
        raise SectionError(f"{name} = {value!r}: must be a positive finite number")
    return number


def _check_poisson(poisson: float) -> float:
    try:
        nu = float(poisson)
    except (TypeError, ValueError):
        raise SectionError(f"poisson = {poisson!r}: must be a finite number in (-1, 0.5)") from None
    if not math.isfinite(nu) or not -1.0 < nu < 0.5:
        raise SectionError(f"poisson = {poisson!r}: must be a finite number in (-1, 0.5)")
    return nu


def square_torsion_coefficient(n_terms: int = 50) -> float:
    """Saint-Venant torsion coefficient beta of a solid square, J = beta * a**4.

    Computed from the classical series for a rectangle with equal sides (Timoshenko &
    Goodier, Theory of Elasticity, Sec. 109):
    beta = (1/3) * (1 - (192 / pi**5) * sum over odd n of tanh(n pi / 2) / n**5),
    which gives beta = 0.140577 (the tabulated 0.1406).

    Args:
        n_terms: number of odd terms kept; the series converges like n**-5.

    Returns:
        The dimensionless coefficient beta.
    """
    odd = np.arange(1, 2 * n_terms, 2, dtype=float)
    series = float(np.sum(np.tanh(odd * math.pi / 2.0) / odd**5))
    return (1.0 - 192.0 / math.pi**5 * series) / 3.0


@dataclass(frozen=True)
class BeamSection:
    """Cross-section and material of a straight prismatic beam (SI units).

    Attributes:
        E: Young's modulus [Pa].
        G: shear modulus [Pa].
        A: cross-section area [m^2].
        Iy: second moment of area about local y (bending in the x-z plane) [m^4].
        Iz: second moment of area about local z (bending in the x-y plane) [m^4].
        J: Saint-Venant torsion constant [m^4].
        rho: density [kg/m^3].
        shear_area_y: effective shear area for shear force along local y [m^2]; None gives
            Euler-Bernoulli bending in the x-y plane.
        shear_area_z: effective shear area for shear force along local z [m^2]; None gives
            Euler-Bernoulli bending in the x-z plane.
    """

    E: float
    G: float
    A: float
    Iy: float
    Iz: float
    J: float
    rho: float
    shear_area_y: float | None = None
    shear_area_z: float | None = None

    def __post_init__(self) -> None:
        for name in ("E", "G", "A", "Iy", "Iz", "J", "rho"):
            object.__setattr__(self, name, _check_positive(name, getattr(self, name)))
        for name in ("shear_area_y", "shear_area_z"):
            value = getattr(self, name)
            if value is not None:
                object.__setattr__(self, name, _check_positive(name, value))

    @property
    def polar_moment(self) -> float:
        """Polar second moment of area Ip = Iy + Iz [m^4] (carries the torsional inertia)."""
        return self.Iy + self.Iz

    @property
    def mass_per_length(self) -> float:
        """Mass per unit length rho * A [kg/m]."""
        return self.rho * self.A

    @property
    def is_timoshenko(self) -> bool:
        """True when at least one bending plane includes shear deformation."""
        return self.shear_area_y is not None or self.shear_area_z is not None

    @classmethod
    def from_properties(
        cls,
        A: float,
        Iy: float,
        Iz: float,
        J: float,
        E: float,
        rho: float,
        poisson: float = 0.3,
        shear_area_y: float | None = None,
        shear_area_z: float | None = None,
    ) -> BeamSection:
        """Section from its geometric properties, with G = E / (2 (1 + poisson)).

        Raises:
            SectionError: a property is not positive and finite, or poisson is outside (-1, 0.5).
        """
        E_checked = _check_positive("E", E)
        nu = _check_poisson(poisson)
        return cls(
            E=E_checked,
            G=E_checked / (2.0 * (1.0 + nu)),
            A=A,
            Iy=Iy,
            Iz=Iz,
            J=J,
            rho=rho,
            shear_area_y=shear_area_y,
            shear_area_z=shear_area_z,
        )

    @classmethod
    def solid_square(
        cls, side: float, E: float, rho: float, poisson: float = 0.3, timoshenko: bool = False,
        shear_coefficient: float | None = None, J: float | None = None,
    ) -> BeamSection:
        """Solid square section of side a: A = a^2, Iy = Iz = a^4/12, J = beta a^4.

        beta = 0.140577 from :func:`square_torsion_coefficient` (the exact series; tables round it
        to 0.1406), or the torsion constant `J` when given. With ``timoshenko=True`` both shear
        areas are kappa A with Cowper's rectangle coefficient kappa = 10 (1 + nu) / (12 + 11 nu),
        or the given `shear_coefficient` (which implies Timoshenko).

        Raises:
            SectionError: side, E or rho not positive and finite, or poisson outside (-1, 0.5).
        """
        a = _check_positive("side", side)
        nu = _check_poisson(poisson)
        area = a * a
        kappa = _shear_coefficient(shear_coefficient, 10.0 * (1.0 + nu) / (12.0 + 11.0 * nu), timoshenko)
        shear = kappa * area if kappa is not None else None
        return cls.from_properties(
            A=area,
            Iy=a**4 / 12.0,
            Iz=a**4 / 12.0,
            J=square_torsion_coefficient() * a**4 if J is None else _check_positive("J", J),
            E=E,
            rho=rho,
            poisson=nu,
            shear_area_y=shear,
            shear_area_z=shear,
        )

    @classmethod
    def solid_circle(
        cls, radius: float, E: float, rho: float, poisson: float = 0.3, timoshenko: bool = False,
        shear_coefficient: float | None = None, J: float | None = None,
    ) -> BeamSection:
        """Solid circular section: A = pi r^2, Iy = Iz = pi r^4 / 4, J = pi r^4 / 2 (or `J`).

        With ``timoshenko=True`` both shear areas are kappa A with Cowper's circle coefficient
        kappa = 6 (1 + nu) / (7 + 6 nu), or the given `shear_coefficient` (which implies Timoshenko).

        Raises:
            SectionError: radius, E or rho not positive and finite, or poisson outside (-1, 0.5).
        """
        r = _check_positive("radius", radius)
        nu = _check_poisson(poisson)
        area = math.pi * r * r
        kappa = _shear_coefficient(shear_coefficient, 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu), timoshenko)
        shear = kappa * area if kappa is not None else None
        return cls.from_properties(
            A=area,
            Iy=math.pi * r**4 / 4.0,
            Iz=math.pi * r**4 / 4.0,
            J=math.pi * r**4 / 2.0 if J is None else _check_positive("J", J),
            E=E,
            rho=rho,
            poisson=nu,
            shear_area_y=shear,
            shear_area_z=shear,
        )


def _shear_coefficient(given: float | None, cowper: float, timoshenko: bool) -> float | None:
    """The shear coefficient kappa of a shaped section: the given one (Timoshenko), Cowper's when
    only ``timoshenko`` is set, None for Euler-Bernoulli."""
    if given is not None:
        kappa = _check_positive("shear_coefficient", given)
        if kappa > 2.0:
            raise SectionError(f"shear_coefficient={given!r} is not allowed; allowed: a number in (0, 2]")
        return kappa
    return cowper if timoshenko else None


def _check_length(length: float) -> float:
    try:
        value = float(length)
    except (TypeError, ValueError):
        raise ElementError(f"length = {length!r}: must be a positive finite number [m]") from None
    if not math.isfinite(value) or value <= 0.0:
        raise ElementError(f"length = {length!r}: must be a positive finite number [m]")
    return value


def _shear_parameter(section: BeamSection, inertia: float, shear_area: float | None, length: float) -> float:
    """Timoshenko shear parameter Phi = 12 E I / (G A_s L^2); zero for Euler-Bernoulli."""
    if shear_area is None:
        return 0.0
    return 12.0 * section.E * inertia / (section.G * shear_area * length**2)


# Local DOF indices of the two bending planes, ordered (w1, theta1, w2, theta2).
_PLANE_XY = np.array([1, 5, 7, 11])
_PLANE_XZ = np.array([2, 4, 8, 10])
# In the x-z plane the nodal rotation ry is minus the slope d(uz)/dx, so the planar matrices
# written for (w, dw/dx) are mapped with this sign flip.
_XZ_SIGN = np.array([1.0, -1.0, 1.0, -1.0])


def _planar_bending_stiffness(EI: float, L: float, phi: float) -> np.ndarray:
    """4x4 bending stiffness on (w1, dw1/dx, w2, dw2/dx), Timoshenko when phi > 0."""
    c = EI / ((1.0 + phi) * L**3)
    return c * np.array(
        [
            [12.0, 6.0 * L, -12.0, 6.0 * L],
            [6.0 * L, (4.0 + phi) * L**2, -6.0 * L, (2.0 - phi) * L**2],
            [-12.0, -6.0 * L, 12.0, -6.0 * L],
            [6.0 * L, (2.0 - phi) * L**2, -6.0 * L, (4.0 + phi) * L**2],
        ]
    )


def _planar_translational_mass(mass: float, L: float, phi: float) -> np.ndarray:
    """4x4 consistent mass of the transverse translation (Friedman & Kosmatka 1993)."""
    p = phi
    m11 = 13.0 / 35.0 + 7.0 / 10.0 * p + p * p / 3.0
    m12 = (11.0 / 210.0 + 11.0 / 120.0 * p + p * p / 24.0) * L
    m13 = 9.0 / 70.0 + 3.0 / 10.0 * p + p * p / 6.0
    m14 = -(13.0 / 420.0 + 3.0 / 40.0 * p + p * p / 24.0) * L
    m22 = (1.0 / 105.0 + 1.0 / 60.0 * p + p * p / 120.0) * L**2
    m24 = -(1.0 / 140.0 + 1.0 / 60.0 * p + p * p / 120.0) * L**2
    matrix = np.array(
        [
            [m11, m12, m13, m14],
            [m12, m22, -m14, m24],
            [m13, -m14, m11, -m12],
            [m14, m24, -m12, m22],
        ]
    )
    return mass / (1.0 + p) ** 2 * matrix


def _planar_rotary_mass(rho_I: float, L: float, phi: float) -> np.ndarray:
    """4x4 consistent rotary inertia of the cross-section rotation (Friedman & Kosmatka 1993)."""
    p = phi
    r11 = 6.0 / 5.0
    r12 = (1.0 / 10.0 - p / 2.0) * L
    r22 = (2.0 / 15.0 + p / 6.0 + p * p / 3.0) * L**2
    r24 = (-1.0 / 30.0 - p / 6.0 + p * p / 6.0) * L**2
    matrix = np.array(
        [
            [r11, r12, -r11, r12],
            [r12, r22, -r12, r24],
            [-r11, -r12, r11, -r12],
            [r12, r24, -r12, r22],
        ]
    )
    return rho_I / (L * (1.0 + p) ** 2) * matrix


def _insert_planes(out: np.ndarray, block_xy: np.ndarray, block_xz: np.ndarray) -> None:
    out[np.ix_(_PLANE_XY, _PLANE_XY)] += block_xy
    out[np.ix_(_PLANE_XZ, _PLANE_XZ)] += _XZ_SIGN[:, None] * block_xz * _XZ_SIGN[None, :]


def _two_node_bar(value: float, dof: int, out: np.ndarray, pattern: np.ndarray) -> None:
    idx = np.array([dof, dof + 6])
    out[np.ix_(idx, idx)] += value * pattern


def beam_stiffness(section: BeamSection, length: float) -> np.ndarray:
    """Local 12x12 stiffness of a straight beam element along local x.

    Axial EA/L and torsion GJ/L on linear interpolation; bending in the x-y plane with E Iz and
    in the x-z plane with E Iy. With a shear area given for a plane, that plane is Timoshenko
    with Phi = 12 E I / (G A_s L^2), so the end-loaded cantilever deflection is
    P L^3 / (3 E I) + P L / (G A_s) exactly.

    Args:
        section: cross-section and material.
        length: element length L [m].

    Returns:
        Symmetric positive semi-definite (12, 12) matrix with exactly six rigid-body zero modes.

    Raises:
        ElementError: length is not positive and finite.
    """
    L = _check_length(length)
    s = section
    k = np.zeros((12, 12))
    bar = np.array([[1.0, -1.0], [-1.0, 1.0]])
    _two_node_bar(s.E * s.A / L, 0, k, bar)
    _two_node_bar(s.G * s.J / L, 3, k, bar)
    phi_y = _shear_parameter(s, s.Iz, s.shear_area_y, L)
    phi_z = _shear_parameter(s, s.Iy, s.shear_area_z, L)
    _insert_planes(
        k,
        _planar_bending_stiffness(s.E * s.Iz, L, phi_y),
        _planar_bending_stiffness(s.E * s.Iy, L, phi_z),
    )
    return k


def beam_consistent_mass(section: BeamSection, length: float, rotary: bool = False) -> np.ndarray:
    """Local 12x12 consistent mass of a beam element along local x.

    Built from the same interpolation as :func:`beam_stiffness`: axial m/6 [[2, 1], [1, 2]]
    with m = rho A L; torsion rho Ip L / 6 [[2, 1], [1, 2]] with Ip = Iy + Iz; transverse
    translation the cubic Hermite mass (m/420 [156, 22L, 54, -13L, ...] for Euler-Bernoulli,
    its shear-dependent form when Phi > 0). With ``rotary=True`` the rotary inertia of the
    cross-section in bending (rho Iz in x-y, rho Iy in x-z) is added.

    Args:
        section: cross-section and material.
        length: element length L [m].
        rotary: include bending rotary inertia.

    Returns:
        Symmetric positive definite (12, 12) matrix; a rigid translation of unit speed has
        kinetic energy 1/2 rho A L.

    Raises:
        ElementError: length is not positive and finite.
    """
    L = _check_length(length)
    s = section
    mass = s.rho * s.A * L
    m = np.zeros((12, 12))
    bar = np.array([[2.0, 1.0], [1.0, 2.0]]) / 6.0
    _two_node_bar(mass, 0, m, bar)
    _two_node_bar(s.rho * s.polar_moment * L, 3, m, bar)
    phi_y = _shear_parameter(s, s.Iz, s.shear_area_y, L)
    phi_z = _shear_parameter(s, s.Iy, s.shear_area_z, L)
    block_xy = _planar_translational_mass(mass, L, phi_y)
    block_xz = _planar_translational_mass(mass, L, phi_z)
    if rotary:
        block_xy = block_xy + _planar_rotary_mass(s.rho * s.Iz, L, phi_y)
        block_xz = block_xz + _planar_rotary_mass(s.rho * s.Iy, L, phi_z)
    _insert_planes(m, block_xy, block_xz)
    return m


def beam_lumped_mass(section: BeamSection, length: float) -> np.ndarray:
    """Local 12x12 diagonal (lumped) mass of a beam element.

    Per node: m/2 on each translation (m = rho A L); rho Ip L / 2 on the twist rx
    (Ip = Iy + Iz, the exact share of the element's polar inertia); m L^2 / 78 on each bending
    rotation ry, rz. The bending value is the HRZ lumping (Hinton, Rock & Zienkiewicz 1976):
    the consistent diagonal (156, 4 L^2) m / 420 scaled by 420/312 so the translational
    diagonal sums to m. It gives the rotations a small positive inertia, so the mass matrix is
    invertible, while adding little to the rigid-body rotary inertia.

    Args:
        section: cross-section and material.
        length: element length L [m].

    Returns:
        Diagonal positive definite (12, 12) matrix.

    Raises:
        ElementError: length is not positive and finite.
    """
    L = _check_length(length)
    mass = section.rho * section.A * L
    bending = mass * L * L / 78.0
    torsion = section.rho * section.polar_moment * L / 2.0
    node = np.array([mass / 2.0, mass / 2.0, mass / 2.0, torsion, bending, bending])
    return np.diag(np.concatenate([node, node]))


def element_rotation(x1: np.ndarray, x2: np.ndarray, up: np.ndarray) -> np.ndarray:
    """Rotation whose columns are the element's local axes in the body (global) frame.

    e_x = (x2 - x1) / |x2 - x1|; e_z = (e_x x up) / |e_x x up|; e_y = e_z x e_x. So the local
    y axis is the part of ``up`` orthogonal to the element (e_y . up > 0) and local x-y is the
    plane spanned by the element and ``up``. A local vector maps to the body frame as
    v_body = R @ v_local.

    Args:
        x1: position of node 1 (3,) [m].
        x2: position of node 2 (3,) [m].
        up: reference vector (3,), not parallel to x2 - x1.

    Returns:
        Proper orthogonal (3, 3) matrix R = [e_x e_y e_z].

    Raises:
        ElementError: coincident nodes, non-finite input, or ``up`` (nearly) parallel to the
            element (sine of the angle below 1e-8).
    """
    p1 = np.asarray(x1, dtype=float).reshape(3)
    p2 = np.asarray(x2, dtype=float).reshape(3)
    ref = np.asarray(up, dtype=float).reshape(3)
    if not (np.all(np.isfinite(p1)) and np.all(np.isfinite(p2)) and np.all(np.isfinite(ref))):
        raise ElementError(f"x1 = {p1}, x2 = {p2}, up = {ref}: all entries must be finite")
    axis = p2 - p1
    length = float(np.linalg.norm(axis))
    scale = max(float(np.linalg.norm(p1)), float(np.linalg.norm(p2)), 1.0)
    if length <= 1e-12 * scale:
        raise ElementError(f"x1 = {p1}, x2 = {p2}: nodes coincide; an element needs length > 0")
    e_x = axis / length
    up_norm = float(np.linalg.norm(ref))
    if up_norm == 0.0:
        raise ElementError(f"up = {ref}: must be a non-zero vector")
    normal = np.cross(e_x, ref / up_norm)
    sine = float(np.linalg.norm(normal))
    if sine < 1e-8:
        raise ElementError(
            f"up = {ref} is parallel to the element axis {e_x}: choose an up vector that is "
            "not parallel to x2 - x1"
        )
    e_z = normal / sine
    e_y = np.cross(e_z, e_x)
    return np.column_stack([e_x, e_y, e_z])


def to_global(k_local: np.ndarray, R: np.ndarray) -> np.ndarray:
    """Transform a local 12x12 element matrix to the body frame: T K T^T, T = diag(R, R, R, R).

    With R from :func:`element_rotation`, u_body = T u_local for each node's translation and
    rotation triple, so the same transformation serves stiffness and mass.

    Args:
        k_local: (12, 12) element matrix in local axes.
        R: (3, 3) rotation with the local axes as columns.

    Returns:
        (12, 12) matrix in the body frame.
    """
    k = np.asarray(k_local, dtype=float)
    rot = np.asarray(R, dtype=float)
    if k.shape != (12, 12) or rot.shape != (3, 3):
        raise ElementError(f"k_local shape {k.shape}, R shape {rot.shape}: need (12, 12) and (3, 3)")
    blocks = k.reshape(4, 3, 4, 3)
    return np.einsum("ia,xayb,jb->xiyj", rot, blocks, rot).reshape(12, 12)


def rigid_body_field(
    nodes: np.ndarray, velocity: np.ndarray, angular_velocity: np.ndarray, about: np.ndarray | None = None
) -> np.ndarray:
    """Nodal DOF vector of a small rigid motion: u_n = v + w x (x_n - about), r_n = w.

    Args:
        nodes: (n, 3) node positions [m].
        velocity: (3,) translation of the point ``about``.
        angular_velocity: (3,) small rotation vector w.
        about: (3,) reference point; the origin when None.

    Returns:
        (6 n,) vector in the ``[ux, uy, uz, rx, ry, rz]`` per-node order.
    """
    x = np.asarray(nodes, dtype=float).reshape(-1, 3)
    v = np.asarray(velocity, dtype=float).reshape(3)
    w = np.asarray(angular_velocity, dtype=float).reshape(3)
    origin = np.zeros(3) if about is None else np.asarray(about, dtype=float).reshape(3)
    field = np.empty((x.shape[0], 6))
    field[:, :3] = v + np.cross(w, x - origin)
    field[:, 3:] = w
    return field.reshape(-1)

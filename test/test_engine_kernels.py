"""Engine kernels against independent computations: SO(3) maps, gradients, tangents, invariance."""
from __future__ import annotations

import numpy as np
import pytest

from ffr.engine.beam_element import BeamSection
from ffr.engine.multibody import ModelError, MultibodySystem
from ffr.geometry.rotations import expm_so3, left_jacobian_inv, logm_so3
from ffr.engine.simulation import IntegratorSettings, Simulation
from ffr.engine.time_functions import TimeFunction, TimeFunctionError

# Tolerances: at most ten times the error measured when they were set (noted beside each), or, where
# that error is round-off, a stated number of eps times the quantity's scale.
EPS = float(np.finfo(float).eps)
SEC = BeamSection.from_properties(A=9e-4, Iy=6.75e-8, Iz=4e-8, J=9e-8, E=7e10, rho=2700.0)


@pytest.mark.parametrize("mag", [1e-9, 1e-6, 1e-4, 1e-2, 0.3, 1.0, 3.0])
def test_log_exp_and_jacobian(mag):
    """exp is orthogonal and log(exp(phi)) = phi to round-off (measured <= 1 eps, bound 10 eps);
    Jl^-1 matches central differences of log up to the difference's round-off, eps |phi| / step
    per evaluation, amplified by phi / sin(phi) near pi: measured 0.2-0.8 of that scale (0.22 at
    3 rad), bound 3x it."""
    rng = np.random.default_rng(int(mag * 1e9) % 1000)
    phi = rng.normal(size=3)
    phi *= mag / np.linalg.norm(phi)
    R = expm_so3(phi)
    assert np.allclose(R.T @ R, np.eye(3), rtol=0, atol=10 * EPS)
    assert np.max(np.abs(logm_so3(R) - phi)) < 10 * EPS * max(1.0, mag)
    J = left_jacobian_inv(phi)
    eps = 1e-6
    Jfd = np.zeros((3, 3))
    for i in range(3):
        d = np.zeros(3)
        d[i] = eps
        Jfd[:, i] = (logm_so3(expm_so3(d) @ R) - logm_so3(expm_so3(-d) @ R)) / (2 * eps)
    fd_roundoff = EPS * mag / eps * (mag / np.sin(mag))
    assert np.max(np.abs(J - Jfd)) < 3 * fd_roundoff


def _two_body_system():
    s = MultibodySystem()
    pts = [[0, 0, 0], [1, 0.2, 0], [2, 0.1, 0.3]]
    for i, p in enumerate(pts):
        s.add_node(f"n{i}", p, rotation=expm_so3(np.array([0.1 * i, 0.2, -0.1 * i])))
    s.add_beam_body("e0", ["n0", "n1"], SEC)
    s.add_beam_body("e1", ["n1", "n2"], SEC, frame=1)
    s.add_rigid_body("n2", 3.0, np.diag([0.3, 0.2, 0.1]))
    return s


def _perturbed(sim, rng):
    sim.x = sim.x + rng.normal(size=sim.x.shape) * 1e-3
    for n in range(sim.x.shape[0]):
        sim.R[n] = expm_so3(rng.normal(size=3) * 1e-2) @ sim.R[n]


def _shift(sim, slot, eps):
    x1, R1 = sim.x.copy(), sim.R.copy()
    for n in range(sim.x.shape[0]):
        for c in range(6):
            if sim.model.dofs[n, c] == slot:
                if c < 3:
                    x1[n, c] += eps
                else:
                    ph = np.zeros(3)
                    ph[c - 3] = eps
                    R1[n] = expm_so3(ph) @ R1[n]
    return x1, R1


def test_elastic_force_is_gradient_of_energy():
    """f_int = dV/dq (absolute coordinates, inertial rotation increments) to 1e-4 relative: the
    one-sided difference's truncation error, measured 4.1e-5."""
    sim = Simulation(_two_body_system().compile())
    _perturbed(sim, np.random.default_rng(1))
    ev0 = sim._evaluate()
    v0, r_int = ev0.elastic, ev0.terms.r_int
    grad = np.zeros(sim.model.ndof)
    eps = 1e-7
    for s in range(sim.model.ndof):
        x0, R0 = sim.x, sim.R
        sim.x, sim.R = _shift(sim, s, eps)
        v1 = sim._evaluate().elastic
        sim.x, sim.R = x0, R0
        grad[s] = (v1 - v0) / eps
    assert np.max(np.abs(grad - r_int)) < 1e-4 * np.max(np.abs(grad))


def test_tangents_match_finite_differences():
    """Kt = d r_int/dq (one-sided FD plus the neglected second-order terms: measured 3.5e-7 of its
    largest entry, bound 3e-6); Ct = d r_int/dw (round-off of the 1e5 N elastic forces in the
    difference: measured 3.8e-8, bound 3e-7)."""
    sim = Simulation(_two_body_system().compile())
    rng = np.random.default_rng(2)
    _perturbed(sim, rng)
    sim.w[:] = rng.normal(size=sim.model.ndof)
    sim.wd[:] = rng.normal(size=sim.model.ndof)
    terms = sim._evaluate(True).terms
    r0, Kt, Ct = terms.r_int, terms.Kt, terms.Ct
    eps = 1e-7
    Kfd = np.zeros_like(Kt)
    Cfd = np.zeros_like(Ct)
    for s in range(sim.model.ndof):
        x0, R0 = sim.x, sim.R
        sim.x, sim.R = _shift(sim, s, eps)
        Kfd[:, s] = (sim._evaluate().terms.r_int - r0) / eps
        sim.x, sim.R = x0, R0
        # r_int is quadratic in w, so a central difference with a large step is exact up to round-off
        h = 1e-3
        sim.w[s] += h
        rp = sim._evaluate().terms.r_int.copy()
        sim.w[s] -= 2 * h
        rm = sim._evaluate().terms.r_int.copy()
        sim.w[s] += h
        Cfd[:, s] = (rp - rm) / (2 * h)
    assert np.max(np.abs(Cfd - Ct)) < 3e-7 * np.max(np.abs(Cfd))
    # the geometric tangent neglects d(Jl^-1)/dtheta and dg/dq, both second order here
    assert np.max(np.abs(Kfd - Kt)) < 3e-6 * np.max(np.abs(Kfd))


def test_rigid_motion_gives_no_strain():
    """Any large rigid rotation + translation of a deformed body leaves its strain energy unchanged, up
    to round-off: deformations of ~1e-3 recovered from coordinates of ~5 m carry eps 5 / 1e-3 ~ 1e-12
    relative; measured 1.9e-13, bound 1.5e-12."""
    sim = Simulation(_two_body_system().compile())
    _perturbed(sim, np.random.default_rng(3))
    v0 = sim._evaluate().elastic
    assert v0 > 0
    Q = expm_so3(np.array([1.2, -2.0, 0.7]))
    sim.x = sim.x @ Q.T + np.array([5.0, -3.0, 2.0])
    sim.R = np.einsum("ij,njk->nik", Q, sim.R)
    v1 = sim._evaluate().elastic
    assert abs(v1 - v0) < 1.5e-12 * v0


def test_rigid_body_node_follows_euler_equations():
    """A node with an inertia tensor accelerates as J_N dw/dt = -w x J_N w (Eqs. 25-26), to round-off
    (measured 1 eps on accelerations of 0.4 rad/s^2, bound 10 eps)."""
    J = np.diag([3.0, 2.0, 1.0])
    R0 = expm_so3(np.array([0.3, -0.2, 0.5]))
    s = MultibodySystem()
    s.add_node("b", [0, 0, 0], rotation=R0)
    s.add_rigid_body("b", 1.0, J)
    s.fix("b", "translation")
    w = np.array([0.1, 1.0, 0.05])
    s.set_initial_velocity("b", angular_velocity=w)
    sim = Simulation(s.compile())
    JN = R0 @ J @ R0.T
    expected = np.linalg.solve(JN, -np.cross(w, JN @ w))
    assert np.allclose(sim.node_acceleration(0).angular, expected, rtol=0, atol=10 * EPS)


def test_prescribed_rotation_and_translation_are_exact():
    """Prescribed coordinates follow their time function exactly at every step (measured 0; bound
    10 eps for the rotation and rate of order 1, 10 eps x 0.05 m for the translation)."""
    s = MultibodySystem()
    s.add_node("a", [0.1, 0, 0])
    s.add_node("b", [0.4, 0, 0])
    s.add_beam_body("rod", ["a", "b"], SEC)
    s.prescribe_rotation("a", [0, 0, 1], {"kind": "constant_rate", "rate": 2.0})
    s.prescribe_translation("a", "y", {"kind": "sinusoid", "amplitude": 0.05, "omega": 3.0})
    s.fix("a", ["x", "z"])
    sim = Simulation(s.compile(), IntegratorSettings(dt=1e-3))
    sim.step(250)
    assert np.allclose(sim.R[0], expm_so3(np.array([0, 0, 2.0 * sim.t])), rtol=0, atol=10 * EPS)
    assert abs(sim.x[0, 1] - 0.05 * np.sin(3.0 * sim.t)) < 10 * EPS * 0.05
    assert np.allclose(sim.node_velocity(0).angular, [0, 0, 2.0], rtol=0, atol=10 * EPS)


def test_spherical_joint_shares_position_only():
    """Two bodies joined by share_position keep one position (exactly) and independent rotations
    (they differ by 1.9e-2 after 0.2 s; bound 1e-3)."""
    s = MultibodySystem()
    s.add_node("o", [0, 0, 0])
    s.add_node("a", [1, 0, 0])
    s.add_node("o2", [0, 0, 0])
    s.add_node("b", [0, 1, 0])
    s.share_position("o2", "o")
    s.add_beam_body("ea", ["o", "a"], SEC)
    s.add_beam_body("eb", ["o2", "b"], SEC)
    s.fix("o", "translation")
    s.add_load("a", force=[0, 0, 1.0], function={"kind": "smooth_step", "start": 0, "end": 1, "t0": 0, "t1": 0.05})
    s.add_load("b", torque=[0, 0, 0.5])
    sim = Simulation(s.compile(), IntegratorSettings(dt=1e-3))
    sim.step(200)
    assert np.array_equal(sim.x[0], sim.x[2])
    assert np.max(np.abs(sim.R[0] - sim.R[2])) > 1e-3


def test_time_functions_derivatives_and_errors():
    """Built-in time functions: derivatives equal central differences (h = 1e-5: round-off eps |f| / h
    plus truncation h^2 |f^(3)| / 6; measured at most 1.9e-10 and 2.6e-10, bounds 1.5e-9 and
    2e-9); bad kinds/params are refused."""
    for spec in ({"kind": "smooth_ramp", "rate": 6.0, "ramp_time": 15.0},
                 {"kind": "sinusoid", "offset": 1.0, "amplitude": 0.2, "omega": 3.0, "phase": 0.4},
                 {"kind": "smooth_step", "start": 0.0, "end": 2.0, "t0": 1.0, "t1": 3.0}):
        f = TimeFunction.from_spec(spec)
        for t in (0.7, 2.1, 9.0):
            h = 1e-5
            assert abs(f(t)[1] - (f(t + h)[0] - f(t - h)[0]) / (2 * h)) < 1.5e-9
            assert abs(f(t)[2] - (f(t + h)[1] - f(t - h)[1]) / (2 * h)) < 2e-9
    with pytest.raises(TimeFunctionError, match="not one of"):
        TimeFunction.from_spec({"kind": "ramp"})
    with pytest.raises(TimeFunctionError, match="ramp_time"):
        TimeFunction.from_spec({"kind": "smooth_ramp", "rate": 1.0, "ramp_time": 0.0})


def test_model_errors_name_the_problem():
    s = MultibodySystem()
    s.add_node("a", [0, 0, 0])
    with pytest.raises(ModelError, match="'zz'"):
        s.fix("a", ["zz"])
    with pytest.raises(ModelError, match="does not exist"):
        s.add_point_mass("nope", 1.0)
    with pytest.raises(ModelError, match="inertia='exact'"):
        MultibodySystem(inertia="exact")
    s2 = MultibodySystem()
    s2.add_node("a", [0, 0, 0])
    s2.add_node("b", [1, 0, 0])
    s2.add_beam_body("e", ["a", "b"], SEC)
    s2.fix("a", "all")
    s2.fix("b", "translation")
    with pytest.raises(ModelError, match="singular"):
        # the rotations of b carry only a vanishing lumped inertia in a massless set-up
        s3 = MultibodySystem()
        s3.add_node("a", [0, 0, 0])
        s3.add_node("b", [1, 0, 0])
        s3.add_superelement("e", ["a", "b"], np.eye(12), np.zeros((12, 12)))
        Simulation(s3.compile())


@pytest.mark.parametrize("damping,modal,kept", [((0.0, 2e-4), 0.0, (0.6, 0.7)), ((0.0, 0.0), 0.05, (0.9, 0.99))])
def test_structural_damping_dissipates_and_balances(damping, modal, kept):
    """Rayleigh or modal damping: energy falls, and kinetic + elastic + dissipated stays constant.

    Stiffness-proportional damping beta takes the first bending mode's energy down by
    exp(-beta omega_1^2 t) = 0.700 over these 2 s (Euler-Bernoulli omega_1 = 29.8 rad/s); higher
    modes lose theirs faster, so 0.6 < kept < 0.7 (measured 0.691). Modal damping acts on the
    fixed-interface modes only (the tip's constraint-mode motion is undamped), so it removes less:
    0.9 < kept < 0.99 (measured 0.978). The balance is integration error at rho_inf = 1: measured
    1.2e-4 and 9.1e-5 of the initial energy, bound 5e-4.
    """
    s = MultibodySystem()
    s.add_node("root", [0, 0, 0])
    s.add_node("tip", [2.0, 0, 0])
    s.add_beam_body("beam", ["root", "tip"], SEC, elements_per_segment=4, n_modes=3, damping=damping,
                    modal_damping=modal)
    s.fix("root", "all")
    s.set_initial_velocity("tip", velocity=[0, 0, 0.05])
    sim = Simulation(s.compile(), IntegratorSettings(dt=5e-4, rho_inf=1.0, tol=1e-12))
    e0 = sim.energies()
    sim.step(4000)
    e1 = sim.energies()
    assert kept[0] * (e0.kinetic + e0.elastic) < e1.kinetic + e1.elastic < kept[1] * (e0.kinetic + e0.elastic)
    assert e1.dissipated > 0
    assert abs(e1.total - e0.total) < 5e-4 * e0.total


def test_static_equilibrium_records_its_elastic_energy():
    """After solve_static the energy record holds the deformed beam's elastic energy (1/2 P delta)."""
    s = MultibodySystem()
    s.add_node("root", [0, 0, 0])
    s.add_node("tip", [2.0, 0, 0])
    s.add_beam_body("beam", ["root", "tip"], SEC, elements_per_segment=4)
    s.fix("root", "all")
    s.add_load("tip", force=[0, 0, 1e-2])
    sim = Simulation(s.compile())
    sim.solve_static()
    e = sim.energies()
    assert e.kinetic == 0.0
    assert e.elastic == sim._evaluate().elastic
    assert e.elastic == pytest.approx(0.5 * 1e-2 * sim.x[1, 2], rel=1e-6)

"""Validation cases of the flexible multibody engine: each returns CaseResults (and draws plots).

Every reference is independent of the engine: beam theory (Euler-Bernoulli frequencies, PL^3/3EI),
conservation laws, rigid-body kinematics, or a published number named in docs/references.md.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ffr.engine.beam_element import BeamSection
from ffr.engine.multibody import MultibodySystem
from ffr.geometry.rotations import expm_so3, logm_so3
from ffr.engine.simulation import IntegratorSettings, Simulation, linearised_frequencies_hz
from ffr.validation.result import CaseResult

BETA_L = (1.875104069, 4.694091133, 7.854757438)  # clamped-free Euler-Bernoulli (Blevins)
EPS = float(np.finfo(float).eps)

# Tolerances: each is at most ten times the error measured when it was set (x86-64, the pinned
# numpy/scipy/numba; `ffr-sim validate` and its --quick variant, which the tests run), or, where
# that error is round-off, a stated number of eps times the quantity's scale. The note of each
# CaseResult says what the error is, what was measured and why the bound is what it is.


def _rel(value: float, reference: float) -> float:
    return abs(value - reference) / abs(reference)


def _case(name, quantity, value, reference, tol, note, relative=True) -> CaseResult:
    err = _rel(value, reference) if relative else abs(value - reference)
    return CaseResult(name, quantity, float(value), float(reference), float(err), float(tol),
                      bool(err <= tol), note)


def _plot(plots: Path | None, name: str, draw) -> None:
    if plots is None:
        return
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    plots.mkdir(parents=True, exist_ok=True)
    fig = draw(plt)
    fig.tight_layout()
    fig.savefig(plots / f"{name}.png", dpi=110)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# linear beam truths through the nonlinear engine
# ---------------------------------------------------------------------------------------------
CANTILEVER = BeamSection.from_properties(A=9e-4, Iy=6.75e-8, Iz=4.0e-8, J=9.1e-8, E=7.0e10,
                                         rho=2700.0, poisson=0.3)


def cantilever_chain(n_el: int, length: float = 2.0, section: BeamSection = CANTILEVER,
                     inertia: str = "consistent") -> MultibodySystem:
    """A clamped beam along x as a chain of 2-node beam superelements (one element per body)."""
    s = MultibodySystem(inertia=inertia)
    for i in range(n_el + 1):
        s.add_node(f"n{i}", [length * i / n_el, 0.0, 0.0])
    for i in range(n_el):
        s.add_beam_body(f"e{i}", [f"n{i}", f"n{i + 1}"], section)
    s.fix("n0", "all")
    return s


def _eb_frequency(n: int, EI: float, mass_per_length: float, length: float) -> float:
    return BETA_L[n] ** 2 * math.sqrt(EI / (mass_per_length * length ** 4)) / (2 * math.pi)


def beam_frequencies(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Bending frequencies of the engine's linearisation vs Euler-Bernoulli, with convergence."""
    L = 2.0
    sec = CANTILEVER
    mpl = sec.rho * sec.A
    meshes = (2, 4, 8) if quick else (2, 4, 8, 16)
    errors = {}
    for n in meshes:
        f = linearised_frequencies_hz(Simulation(cantilever_chain(n, L).compile()))
        # bending in x-z uses Iy, in x-y uses Iz; the two families interleave in the spectrum
        fy = [_eb_frequency(k, sec.E * sec.Iy, mpl, L) for k in range(3)]
        fz = [_eb_frequency(k, sec.E * sec.Iz, mpl, L) for k in range(3)]
        ours_y = [min(f, key=lambda v: abs(v - ref)) for ref in fy]
        ours_z = [min(f, key=lambda v: abs(v - ref)) for ref in fz]
        errors[n] = (ours_y, fy, ours_z, fz)
    out = []
    n_ref = 8
    ours_y, fy, ours_z, fz = errors[n_ref]
    # The error is the discretisation error of 8 cubic Hermite elements with consistent mass
    # (O(h^4), from above); measured 2.08e-6, 8.00e-5, 6.08e-4 for modes 1-3 in both planes
    # (a deterministic eigenvalue problem, the same in quick and full runs): bounds about 5x that.
    freq_tol = (1e-5, 4e-4, 3e-3)
    measured = ("2.08e-6", "8.00e-5", "6.08e-4")
    for k in range(3):
        note = (f"relative; reference Euler-Bernoulli beta_n L; error = discretisation error of {n_ref} cubic "
                f"elements (O(h^4)), measured {measured[k]}, bound {freq_tol[k]:g} (~5x)")
        out.append(_case("cantilever_frequencies", f"bending mode {k + 1} (x-z), {n_ref} elements [Hz]",
                         ours_y[k], fy[k], freq_tol[k], note))
        out.append(_case("cantilever_frequencies", f"bending mode {k + 1} (x-y), {n_ref} elements [Hz]",
                         ours_z[k], fz[k], freq_tol[k], note))
    errs3 = [_rel(errors[n][0][2], errors[n][1][2]) for n in meshes]
    monotone = all(b < a for a, b in zip(errs3, errs3[1:]))
    # Measured order of the mode-3 error between the two finest meshes. Theory: O(h^4) for cubic
    # Hermite elements with consistent mass. Measured 3.94 (8 -> 16 elements, full run) and 3.66
    # (4 -> 8, quick run, still pre-asymptotic). The band 4 +/- 0.5 rejects order 3 and the order 2
    # of a lumped-mass or lower-order element, which the former ratio check err(16)/err(2) < 0.05
    # accepted (order 2 gives 1/64 over three halvings).
    order = math.log2(errs3[-2] / errs3[-1])
    out.append(CaseResult("cantilever_convergence", f"mode 3 error order, {meshes[-2]} -> {meshes[-1]} elements",
                          order, 4.0, abs(order - 4.0), 0.5, monotone and abs(order - 4.0) <= 0.5,
                          "log2 of the error ratio; O(h^4) expected; measured 3.94 (8 -> 16) and 3.66 (4 -> 8, "
                          "quick); band +/- 0.5 rejects orders 2 and 3; errors "
                          + ", ".join(f"{n}: {e:.2e}" for n, e in zip(meshes, errs3)) + " (must fall monotonically)"))

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5, 3.6))
        for k in range(3):
            ax.loglog(meshes, [_rel(errors[n][0][k], errors[n][1][k]) for n in meshes], "o-", label=f"mode {k + 1}")
        ax.set_xlabel("elements")
        ax.set_ylabel("relative frequency error")
        ax.set_title("Cantilever vs Euler-Bernoulli")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        return fig
    _plot(plots, "cantilever_convergence", draw)
    return out


def beam_statics(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Small static tip loads: PL^3/3EI, PL^2/2EI, TL/GJ and NL/EA (linear regime, 4 elements).

    The elements' local y axis is the global z axis (up = z), so a load along global z bends the
    beam in its local x-y plane (stiffness E Iz) and one along global y in the x-z plane (E Iy).
    """
    L = 2.0
    sec = CANTILEVER
    out = []
    w_z = 1e-2 * L ** 3 / (3 * sec.E * sec.Iz)
    w_y = 1e-2 * L ** 3 / (3 * sec.E * sec.Iy)
    u_ax = 1.0 * L / (sec.E * sec.A)
    # Euler-Bernoulli elements are exact for end loads, so what remains is (a) the engine's geometric
    # nonlinearity, which a linear formula does not have: relative (w/L)^2 (measured 0.96 (w/L)^2 for the
    # deflections and 0.77 (w/L)^2 for the rotation, at 1e-2, 1e-1 and 1 N alike), bound 3 (w/L)^2;
    # and (b) round-off: the twist is exact to 1 eps (bound 100 eps), and the 32 nm axial extension is
    # read from a 2 m coordinate, one ulp of which is 1.4e-8 of it (measured 0.37 ulp, bound 4 ulp).
    nonlin = "relative; error = geometric nonlinearity, measured {m} (w/L)^2 = {v}, bound 3 (w/L)^2"
    cases = [("bending about local z", dict(force=[0, 0, 1e-2]), lambda sim, n: sim.x[n, 2], w_z,
              3.0 * (w_z / L) ** 2, nonlin.format(m=0.96, v="2.2e-11")),
             ("bending about local y", dict(force=[0, 1e-2, 0]), lambda sim, n: sim.x[n, 1], w_y,
              3.0 * (w_y / L) ** 2, nonlin.format(m=0.96, v="7.7e-12")),
             ("bending rotation", dict(force=[0, 0, 1e-2]), lambda sim, n: -logm_so3(sim.R[n])[1],
              1e-2 * L ** 2 / (2 * sec.E * sec.Iz), 3.0 * (w_z / L) ** 2, nonlin.format(m=0.77, v="1.7e-11")),
             ("torsion", dict(torque=[1e-2, 0, 0]), lambda sim, n: logm_so3(sim.R[n])[0], 1e-2 * L / (sec.G * sec.J),
              100 * EPS, "relative; round-off (measured 2.1e-16 = 1 eps), bound 100 eps"),
             ("axial", dict(force=[1.0, 0, 0]), lambda sim, n: sim.x[n, 0] - L, u_ax, 4 * np.spacing(L) / u_ax,
              "relative; round-off: x is a 2 m coordinate, 1 ulp = 1.4e-8 of the extension; measured 5.2e-9 "
              "(0.37 ulp), bound 4 ulp = 5.6e-8")]
    for label, load, measure, ref, tol, note in cases:
        s = cantilever_chain(4, L)
        s.add_load("n4", **load)
        sim = Simulation(s.compile())
        sim.solve_static()
        out.append(_case("static_tip", f"{label} (4 elements)", measure(sim, 4), ref, tol, note))
    return out


def rigid_invariance(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Large rigid rotations and translations of a flexible body: zero strain energy and force."""
    sec = CANTILEVER
    s = MultibodySystem()
    pts = np.array([[0, 0, 0], [1.0, 0.3, 0.0], [2.0, 0.1, 0.4], [2.5, -0.4, 0.6]])
    for i, p in enumerate(pts):
        s.add_node(f"n{i}", p)
    s.add_beam_body("b", ["n0", "n1", "n2", "n3"], sec, elements_per_segment=3, n_modes=4, frame=1)
    sim = Simulation(s.compile())
    k_max = float(np.max(np.abs(s.bodies[0].K)))
    worst_f = 0.0
    x_max = 0.0
    worst_v = 0.0
    rng = np.random.default_rng(7)
    for angle in (0.5, 2.0, 3.0):
        axis = rng.normal(size=3)
        axis /= np.linalg.norm(axis)
        Q = expm_so3(axis * angle)
        shift = rng.normal(size=3) * 10.0
        sim.x = pts @ Q.T + shift
        sim.R = np.array([Q for _ in pts])
        x_max = max(x_max, float(np.max(np.abs(sim.x))))
        ev = sim._evaluate()
        worst_v = max(worst_v, abs(ev.elastic))
        worst_f = max(worst_f, float(np.max(np.abs(ev.terms.r_int))))
    # Round-off scales: coordinates known to eps |x|max, acting on the largest stiffness entry, give a
    # force eps |x|max |K|max = 3.3e-7 N and an energy 1/2 |K|max (eps |x|max)^2 = 5.3e-22 J. Measured
    # 0.29 and 0.11 of these (fixed seed, deterministic); bounds 2x and 1x the scale (7x and 9x the
    # measured values). A wrong frame gives forces of order |K| x rotation, ~1e8 N here.
    f_scale = EPS * x_max * k_max
    tol_f = 2.0 * f_scale
    tol_v = 0.5 * k_max * (EPS * x_max) ** 2
    return [CaseResult("rigid_invariance", "max |elastic force| under rigid motion [N]", worst_f, 0.0, worst_f,
                       tol_f, worst_f <= tol_f,
                       "rotations 0.5, 2, 3 rad about random axes + 10 m shifts; round-off, measured 0.29 eps |x|max "
                       "|K|max, bound 2 eps |x|max |K|max (a wrong frame gives ~1e8 N here)"),
            CaseResult("rigid_invariance", "max elastic energy under rigid motion [J]", worst_v, 0.0, worst_v,
                       tol_v, worst_v <= tol_v,
                       "absolute; round-off, measured 0.11 of the bound 1/2 |K|max (eps |x|max)^2")]


# ---------------------------------------------------------------------------------------------
# conservation
# ---------------------------------------------------------------------------------------------
def _conservation_run(system: MultibodySystem, t_end: float, dt: float, rho_inf: float = 1.0):
    sample = max(1, int(round(0.1 / dt)))
    sim = Simulation(system.compile(), IntegratorSettings(dt=dt, rho_inf=rho_inf, tol=1e-11))
    H0 = sim.angular_momentum()
    E0 = sim.energies().total
    ts, hs, es = [0.0], [0.0], [0.0]
    while sim.t < t_end - 1e-9:
        sim.step(sample)
        ts.append(sim.t)
        hs.append(float(np.linalg.norm(sim.angular_momentum() - H0) / np.linalg.norm(H0)))
        es.append(float((sim.energies().total - E0) / E0))
    return np.array(ts), np.array(hs), np.array(es)


def rigid_body_conservation(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Torque-free asymmetric rigid body (Euler's Eqs. 25-26): momentum and energy over 100 s."""
    J = np.diag([3.0, 2.0, 1.0])

    def system():
        s = MultibodySystem()
        s.add_node("body", [0, 0, 0])
        s.add_rigid_body("body", 10.0, J)
        s.fix("body", "translation")
        s.set_initial_velocity("body", angular_velocity=[0.1, 1.0, 0.05])
        return s
    t_end = 20.0 if quick else 100.0
    t1, h1, e1 = _conservation_run(system(), t_end, 1e-3)
    t2, h2, e2 = _conservation_run(system(), t_end, 5e-4)
    order = math.log2(h1[-1] / h2[-1]) if h2[-1] > 0 else float("inf")

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5.5, 3.6))
        ax.semilogy(t1, np.abs(h1) + 1e-18, label="|dH|/|H|, dt = 1 ms")
        ax.semilogy(t2, np.abs(h2) + 1e-18, label="|dH|/|H|, dt = 0.5 ms")
        ax.semilogy(t1, np.abs(e1) + 1e-18, label="|dE|/E, dt = 1 ms")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("relative drift")
        ax.set_title("Torque-free rigid body")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        return fig
    _plot(plots, "rigid_body_conservation", draw)
    # The drifts are integration error (deterministic). Measured: momentum 3.2e-7 (100 s) / 3.8e-7 (20 s,
    # quick), bound 3e-6; order 2.0030 / 2.0028, band 2 +/- 0.025; energy 3.1e-9 / 1.6e-9, bound 1e-8.
    return [CaseResult("rigid_body_torque_free", f"angular momentum drift over {t_end:.0f} s (rel)", h1[-1], 0.0,
                       h1[-1], 3e-6, h1[-1] <= 3e-6, "inertial H; second-order integrator at dt = 1 ms; "
                       "measured 3.2e-7 (100 s) / 3.8e-7 (20 s), bound 3e-6"),
            CaseResult("rigid_body_torque_free", "momentum error order (dt halved)", order, 2.0, abs(order - 2.0),
                       0.025, abs(order - 2.0) <= 0.025, "log2 of the error ratio; must be the integrator's order "
                       "2; measured 2.0030 (100 s) / 2.0028 (20 s), band +/- 0.025"),
            CaseResult("rigid_body_torque_free", f"energy drift over {t_end:.0f} s (rel)", abs(e1[-1]), 0.0,
                       abs(e1[-1]), 1e-8, abs(e1[-1]) <= 1e-8, "rho_inf = 1; measured 3.1e-9 (100 s) / 1.6e-9 "
                       "(20 s), bound 1e-8")]


def flexible_spin_conservation(plots: Path | None, quick: bool) -> list[CaseResult]:
    """A free-free flexible beam, spinning and vibrating: momentum and energy over 100 s."""
    sec = CANTILEVER
    s = MultibodySystem()
    n_el = 4
    for i in range(n_el + 1):
        s.add_node(f"n{i}", [2.0 * i / n_el - 1.0, 0.0, 0.0])
    for i in range(n_el):
        s.add_beam_body(f"e{i}", [f"n{i}", f"n{i + 1}"], sec)
    omega = np.array([0.3, 0.2, 2.0])
    for i, node in enumerate(s.nodes):
        # rigid spin plus a bending velocity field so the beam also vibrates
        v = np.cross(omega, node.position) + np.array([0.0, 0.0, 0.02 * math.cos(math.pi * node.position[0])])
        s.set_initial_velocity(i, v, omega)
    t_end = 20.0 if quick else 100.0
    t, h, e = _conservation_run(s, t_end, 1e-3)
    _, h2, e2 = _conservation_run(s, t_end, 5e-4)
    dh, dh2 = float(np.max(h)), float(np.max(h2))
    de, de2 = float(np.max(np.abs(e))), float(np.max(np.abs(e2)))

    def draw(plt):
        fig, ax = plt.subplots(figsize=(5.5, 3.6))
        ax.semilogy(t, np.abs(h) + 1e-18, label="|dH|/|H|, 1 ms")
        ax.semilogy(t, np.abs(e) + 1e-18, label="|dE|/E, 1 ms")
        ax.semilogy(t, np.abs(h2) + 1e-18, "--", label="|dH|/|H|, 0.5 ms")
        ax.semilogy(t, np.abs(e2) + 1e-18, "--", label="|dE|/E, 0.5 ms")
        ax.set_xlabel("t [s]")
        ax.set_ylabel("relative drift")
        ax.set_title("Free spinning flexible beam")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        return fig
    _plot(plots, "flexible_spin_conservation", draw)
    # Integration error (deterministic). Measured: momentum 2.3e-6 (100 s) / 2.2e-6 (20 s), energy
    # 4.2e-6 / 4.2e-6: bounds 1e-5 (4x, 2.4x). Drift ratios when dt halves: 3.957 and 4.02 (100 s),
    # 4.02 and 3.99 (20 s); both must lie within 4 +/- 0.15 (the former check, min ratio >= 2.5,
    # accepted order 1.3).
    ratio = max((dh / dh2, de / de2), key=lambda r: abs(r - 4.0))
    return [CaseResult("flexible_spin", f"angular momentum drift over {t_end:.0f} s (rel), dt 1 ms", dh, 0.0, dh,
                       1e-5, dh <= 1e-5, "inertial H of all mass elements, rho_inf = 1; measured 2.3e-6 (100 s) / "
                       "2.2e-6 (20 s), bound 1e-5"),
            CaseResult("flexible_spin", f"energy drift over {t_end:.0f} s (rel), dt 1 ms", de, 0.0, de, 1e-5,
                       de <= 1e-5, "kinetic + elastic, rho_inf = 1; measured 4.2e-6 (100 s and 20 s), bound 1e-5"),
            CaseResult("flexible_spin", "drift ratio dt 1 ms / 0.5 ms (momentum, energy: the farther from 4)", ratio,
                       4.0, abs(ratio - 4.0), 0.15, abs(ratio - 4.0) <= 0.15,
                       f"second order: 4 expected (momentum {dh / dh2:.3f}, energy {de / de2:.3f}); measured at most "
                       "0.043 from 4 (100 s) and 0.02 (20 s), band +/- 0.15; the drift is integration error, not a "
                       "modelling leak")]


# ---------------------------------------------------------------------------------------------
# mechanisms
# ---------------------------------------------------------------------------------------------
def slider_crank_system(n_per_half: int = 1, radius: float = 0.006) -> MultibodySystem:
    """Flexible slider-crank (Jonker 1988 as used by the paper): rigid crank 0.15 m at 150 rad/s,
    steel connector 0.3 m, circular section, slider mass half the connector's; crank and connector
    aligned at t = 0 and started on the rigid-body trajectory; frame at the connector midpoint."""
    L1, L2, om = 0.15, 0.30, 150.0
    sec = BeamSection.solid_circle(radius, 2.0e11, 7800.0, 0.3)
    s = MultibodySystem()
    s.add_node("A", [L1, 0.0, 0.0])
    s.add_node("M", [L1 + L2 / 2, 0.0, 0.0])
    s.add_node("B", [L1 + L2, 0.0, 0.0])
    s.add_beam_body("connector", ["A", "M", "B"], sec, elements_per_segment=n_per_half, frame=1)
    s.prescribe_translation("A", "x", {"kind": "sinusoid", "amplitude": L1, "omega": om, "phase": math.pi / 2})
    s.prescribe_translation("A", "y", {"kind": "sinusoid", "amplitude": L1, "omega": om, "phase": 0.0})
    s.fix("A", ["z", "rx", "ry"])
    s.fix("M", ["z", "rx", "ry"])
    s.fix("B", ["y", "z", "rx", "ry"])
    s.add_point_mass("B", 0.5 * sec.rho * sec.A * L2)
    beta_dot = -L1 * om / L2  # rigid connector rate at phi = 0
    for name, xpos in (("A", L1), ("M", L1 + L2 / 2), ("B", L1 + L2)):
        v = np.cross([0, 0, beta_dot], [xpos - (L1 + L2), 0.0, 0.0])
        s.set_initial_velocity(name, v, [0.0, 0.0, beta_dot])
    return s


def slider_crank(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Slider-crank: energy balance with the driver's work, slider vs rigid kinematics, deflection."""
    L1, L2, om = 0.15, 0.30, 150.0
    s = slider_crank_system()
    dt = 2e-5
    sim = Simulation(s.compile(), IntegratorSettings(dt=dt, rho_inf=0.9, tol=1e-10))
    A, M, B = (s.node_index(n) for n in "AMB")
    t_end = 0.05 if quick else 0.1
    rec = []
    E0 = sim.energies().total
    while sim.t < t_end - 1e-12:
        sim.step(10)
        xa, xm, xb = sim.x[A], sim.x[M], sim.x[B]
        u = (xb - xa) / np.linalg.norm(xb - xa)
        defl = float(np.cross(u, xm - 0.5 * (xa + xb))[2])
        phi = om * sim.t
        x_rigid = L1 * math.cos(phi) + math.sqrt(L2 ** 2 - (L1 * math.sin(phi)) ** 2)
        e = sim.energies()
        rec.append((sim.t, defl, xb[0], x_rigid, e.kinetic, e.elastic, e.external_work, e.total - E0))
    r = np.array(rec)
    kin_max = float(np.max(r[:, 4]))
    bal = float(np.max(np.abs(r[:, 7]))) / kin_max
    dev = float(np.max(np.abs(r[:, 2] - r[:, 3])))
    peak = float(np.max(np.abs(r[:, 1])))
    sec = s.bodies[0].mesh.sections
    sec = sec[0] if isinstance(sec, list) else sec
    qs = 5.0 * sec.rho * sec.A * L1 * om ** 2 * L2 ** 4 / (768.0 * sec.E * sec.Iy)

    def draw(plt):
        fig, axs = plt.subplots(2, 1, figsize=(6, 5.5), sharex=True)
        axs[0].plot(r[:, 0] * om, r[:, 1] * 1e3)
        axs[0].set_ylabel("midpoint deflection [mm]")
        axs[0].set_title("Flexible slider-crank (150 rad/s)")
        axs[0].grid(True, alpha=0.3)
        axs[1].plot(r[:, 0] * om, r[:, 4], label="kinetic")
        axs[1].plot(r[:, 0] * om, r[:, 5], label="elastic")
        axs[1].plot(r[:, 0] * om, r[:, 6], label="driver work")
        axs[1].plot(r[:, 0] * om, r[:, 7], label="total - total(0)")
        axs[1].set_xlabel("crank angle [rad]")
        axs[1].set_ylabel("energy [J]")
        axs[1].grid(True, alpha=0.3)
        axs[1].legend(fontsize=8)
        return fig
    _plot(plots, "slider_crank", draw)
    return [CaseResult("slider_crank", "energy balance |total - total(0)| / max kinetic", bal, 0.0, bal, 1e-4,
                       bal <= 1e-4, "driver work booked as external work (Eq. 16); rho_inf 0.9 damps kHz axial modes; "
                       "the imbalance is that numerical dissipation plus integration error: measured 1.4e-5 (0.1 s) / "
                       "1.3e-5 (0.05 s), bound 1e-4"),
            CaseResult("slider_crank", "max |slider - rigid kinematics| [m]", dev, 0.0, dev, 1e-4, dev <= 1e-4,
                       "reference: rigid slider-crank x = L1 cos(phi) + sqrt(L2^2 - L1^2 sin^2 phi); the "
                       "difference is the connector's elastic shortening: measured 3.3e-5 m, bound 1e-4 m (3x)"),
            CaseResult("slider_crank", "peak midpoint deflection / quasi-static estimate", peak / qs, 1.5,
                       abs(peak / qs - 1.5), 0.5, 1.0 <= peak / qs <= 2.0,
                       f"peak {peak * 1e3:.3f} mm; estimate {qs * 1e3:.3f} mm = midspan deflection of a simply "
                       "supported rod under the triangular inertia load rho A L1 omega^2 (5 q L^4 / 768 EI); "
                       "a start on the rigid trajectory is a suddenly applied load, so the dynamic peak lies "
                       "between 1x and 2x (measured 1.60 (0.1 s) / 1.58 (0.05 s): 0.10 from the band centre, "
                       "half-width 0.5). No published curve of this variant was available "
                       "(docs/references.md)")]


def spherical_beam(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Cardona's spherical-jointed beam: spin rate after the 10.2 s torque vs the rigid rod, energy."""
    from ffr.models.model_file import load_model

    lm = load_model("spherical_beam")
    sim = lm.simulation()
    s = lm.system
    tip = s.node_index("T")
    L = float(np.linalg.norm(s.nodes[tip].position))
    sec = s.bodies[0].mesh.sections
    sec = sec[0] if isinstance(sec, list) else sec
    mass = sec.rho * sec.A * L
    I_z = mass * L ** 2 / 3.0  # slender rod about the vertical through the joint (it lies horizontal)
    t_end = 12.0 if quick else 20.0
    rec = []
    w_at = None
    E0 = sim.energies().total
    while sim.t < t_end - 1e-9:
        sim.step(20)
        xt = sim.x[tip]
        vt = sim.node_velocity(tip).linear
        rate = float(np.cross(xt, vt)[2] / (xt[0] ** 2 + xt[1] ** 2))
        e = sim.energies()
        rec.append((sim.t, rate, e.kinetic, e.elastic, e.external_work, e.total - E0))
        if w_at is None and sim.t >= 10.2 - 1e-9:
            w_at = rate
    r = np.array(rec)
    ref = 0.2 * 10.2 / I_z
    bal = float(np.max(np.abs(r[:, 5]))) / float(np.max(r[:, 2]))

    def draw(plt):
        fig, axs = plt.subplots(2, 1, figsize=(6, 5.5), sharex=True)
        axs[0].plot(r[:, 0], r[:, 1])
        axs[0].axhline(ref, ls="--", c="k", lw=0.8, label="rigid rod at 10.2 s")
        axs[0].set_ylabel("rate about vertical [rad/s]")
        axs[0].set_title("Spherical-jointed beam (Cardona)")
        axs[0].legend(fontsize=8)
        axs[0].grid(True, alpha=0.3)
        for k, lab in ((2, "kinetic"), (3, "elastic"), (4, "external work"), (5, "total - total(0)")):
            axs[1].plot(r[:, 0], r[:, k], label=lab)
        axs[1].set_xlabel("t [s]")
        axs[1].set_ylabel("energy [J]")
        axs[1].legend(fontsize=8)
        axs[1].grid(True, alpha=0.3)
        return fig
    _plot(plots, "spherical_beam", draw)
    return [_case("spherical_beam", "rate about the vertical at 10.2 s [rad/s]", w_at, ref, 5e-3,
                  "reference: rigid slender rod, torque x time / (m L^2/3); the first bending mode is ~350x faster; "
                  "the difference is the elastic vibration of the tip: measured 7.6e-4, bound 5e-3 (6.6x)"),
            CaseResult("spherical_beam", "energy balance |total - total(0)| / max kinetic", bal, 0.0, bal, 5e-5,
                       bal <= 5e-5, "includes the 100 N tip impulse at 10.2 s; integration error and numerical "
                       "dissipation: measured 6.0e-6 (20 s) / 5.5e-6 (12 s, quick), bound 5e-5")]


def _spin_up(kind: str, n_el: int, dt: float, t_end: float):
    E = 7e10
    sec = BeamSection.from_properties(A=2.8e7 / E, Iy=1.4e4 / E, Iz=1.4e4 / E, J=2.8e4 / E, E=E,
                                      rho=1.2 / (2.8e7 / E))
    s = MultibodySystem()
    s.add_node("hub", [0, 0, 0])
    s.fix("hub", "translation")
    s.prescribe_rotation("hub", [0, 0, 1], {"kind": "smooth_ramp", "rate": 6.0, "ramp_time": 15.0})
    if kind == "chain":
        prev = "hub"
        for i in range(n_el):
            s.add_node(f"b{i + 1}", [10.0 * (i + 1) / n_el, 0, 0])
            s.add_beam_body(f"e{i}", [prev, f"b{i + 1}"], sec)
            prev = f"b{i + 1}"
        tip = prev
    else:
        s.add_node("tip", [10.0, 0, 0])
        s.add_beam_body("beam", ["hub", "tip"], sec, elements_per_segment=n_el, n_modes=4)
        tip = "tip"
    sim = Simulation(s.compile(), IntegratorSettings(dt=dt))
    ti = s.node_index(tip)
    rec = []
    diverged = False
    from ffr.engine.simulation import IntegrationError
    try:
        while sim.t < t_end - 1e-9:
            sim.step(50)
            rec.append((sim.t, float((sim.R[0].T @ sim.x[ti])[1])))
            if abs(rec[-1][1]) > 10.0:
                diverged = True
                break
    except IntegrationError:
        diverged = True
    return np.array(rec), diverged


def spin_up_beam(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Kane's spin-up beam: peak tip deflection within a band of the quasi-static estimate, converged in
    mesh and step; the linear superelement diverges."""
    t_end = 20.0
    base, _ = _spin_up("chain", 6, 1e-3, t_end)
    fine, _ = _spin_up("chain", 12, 1e-3, t_end)
    half, _ = _spin_up("chain", 6, 5e-4, t_end)
    lin, diverged = _spin_up("single", 10, 1e-3, t_end)
    peak = float(np.max(np.abs(base[:, 1])))
    peak_fine = float(np.max(np.abs(fine[:, 1])))
    peak_half = float(np.max(np.abs(half[:, 1])))
    # Quasi-static estimate (docs/references.md section 3): the tip deflection of the non-rotating
    # cantilever (EI = 1.4e4 N m^2, rho A = 1.2 kg/m, L = 10 m: the section of _spin_up) under the
    # inertia load of the peak angular acceleration 2 Omega_s / T = 0.8 rad/s^2, linearly varying
    # along the arm (q0 = rho A alpha L): 11 q0 L^4 / (120 EI) = 0.629 m. The ramp is nine first
    # periods long, so the dynamic overshoot is ~1 %; centrifugal stiffening at the 2.5-3 rad/s
    # reached at the peak lowers the deflection by 8-11 % (first mode, Southwell coefficient 1.19).
    # So the peak lies in [0.85, 1.0] x the estimate: measured 0.932 (6 elements) and 0.917 (12),
    # i.e. 0.07 from the upper and 0.08 from the lower end (five times the 1.6 % mesh difference).
    # Without stiffening the rotating-frame stiffness omega_1^2 - Omega^2 would give 1.8-2.7x and then
    # grow; a halved inertia load would give ~0.47.
    EI, rho_A, L_arm, alpha = 1.4e4, 1.2, 10.0, 2 * 6.0 / 15.0
    w_qs = 11.0 * rho_A * alpha * L_arm * L_arm ** 4 / (120.0 * EI)
    band = (0.85, 1.0)
    centre, half_width = 0.5 * (band[0] + band[1]), 0.5 * (band[1] - band[0])

    def draw(plt):
        fig, ax = plt.subplots(figsize=(6, 3.8))
        ax.plot(base[:, 0], base[:, 1], label="6 elements, 1 ms")
        ax.plot(fine[:, 0], fine[:, 1], "--", label="12 elements, 1 ms")
        ax.plot(half[:, 0], half[:, 1], ":", label="6 elements, 0.5 ms")
        ax.plot(lin[:, 0], np.clip(lin[:, 1], -2, 2), label="one linear superelement (no stiffening)")
        ax.set_ylim(-2, 2)
        ax.set_xlabel("t [s]")
        ax.set_ylabel("tip deflection in hub frame [m]")
        ax.set_title("Spin-up beam, 6 rad/s after 15 s")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        return fig
    _plot(plots, "spin_up_beam", draw)
    return [CaseResult("spin_up_beam", "peak tip deflection, 6 elements / quasi-static estimate", peak / w_qs, centre,
                       abs(peak / w_qs - centre), half_width, band[0] <= peak / w_qs <= band[1],
                       f"peak {peak:.3f} m; estimate {w_qs:.3f} m = 11 q0 L^4 / 120 EI under the peak inertia load "
                       "rho A (2 Omega_s / T) x; stiffening lowers it 8-11 %, the slow ramp adds ~1 %: band "
                       "[0.85, 1.0] (measured 0.932; 0.917 at 12 elements)"),
            _case("spin_up_beam", "peak tip deflection, 12 vs 6 elements", peak_fine, peak, 0.02,
                  "relative: mesh convergence; measured 1.6e-2, bound 2e-2"),
            _case("spin_up_beam", "peak tip deflection, dt 0.5 ms vs 1 ms", peak_half, peak, 3e-5,
                  "relative: step convergence (second order, deterministic); measured 4.8e-6, bound 3e-5"),
            CaseResult("spin_up_beam", "linear superelement (no geometric stiffening) diverges", float(diverged), 1.0,
                       0.0 if diverged else 1.0, 0.0, diverged,
                       "one body, frame at the root, 4 modes: must blow up above the 3.8 rad/s first frequency")]


# ---------------------------------------------------------------------------------------------
# the satellite models
# ---------------------------------------------------------------------------------------------
def satellites(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Chaser and stack: clamped panel frequencies vs Euler-Bernoulli, inertia vs Eqs. 18 and 20."""
    from ffr.models.satellites import J_CHASER, J_STACK, build, chaser_spec, stack_spec, panel_section

    out = []
    # The error is the discretisation error of the cubic panel elements (O(h^4), from above): measured
    # 4.75e-3 (1 element), 1.01e-4 (3), 1.35e-5 (5; the stack's panel too), deterministic: bounds 1e-2,
    # 5e-4 and 1e-4 (2.1x, 4.9x, 7.4x).
    panel_tol = {1: (1e-2, "4.75e-3"), 3: (5e-4, "1.01e-4"), 5: (1e-4, "1.35e-5")}
    for elements in (1, 3, 5):
        spec = chaser_spec(elements=elements)
        sat = build(spec)
        sat.system.fix("hub", "rotation")
        f = linearised_frequencies_hz(Simulation(sat.system.compile()), drop_below_hz=1e-6)
        p = spec.panels[0]
        sec = panel_section(p)
        ref = _eb_frequency(0, sec.E * sec.Iy, sec.rho * sec.A, p.length)
        tol, measured = panel_tol[elements]
        out.append(_case("chaser_panel", f"first bending, {elements} element(s), root clamped [Hz]", f[0], ref, tol,
                         f"relative; Euler-Bernoulli with Table 1 E = {p.E:.3g} Pa; discretisation error, measured "
                         f"{measured}, bound {tol:g}"))
    spec = stack_spec()
    sat = build(spec)
    sat.system.fix("hub", "rotation")
    f = linearised_frequencies_hz(Simulation(sat.system.compile()), drop_below_hz=1e-6)
    p = spec.panels[0]
    sec = panel_section(p)
    ref = _eb_frequency(0, sec.E * sec.Iy, sec.rho * sec.A, p.length)
    out.append(_case("stack_panel", "Envisat panel first bending, 5 elements, root clamped [Hz]", f[0], ref, 1e-4,
                     "relative; Euler-Bernoulli, E = 1.71e11 Pa; discretisation error, measured 1.35e-5, bound 1e-4"))
    # The inertia errors are round-off (measured at most 1 eps: 1.7e-16 rigid, 2.2e-16 lumped): bound
    # 100 eps; the lumped hub's axes normal to the panel are sized exactly by Eq. 23.
    for name, mk, J in (("chaser", chaser_spec, J_CHASER), ("stack", stack_spec, J_STACK)):
        rep = build(mk(hub_model="rigid")).report
        err = float(np.max(np.abs(rep["model_inertia_error_rel"])))
        out.append(CaseResult(f"{name}_inertia", "rigid hub: max |model - Eq.| / Eq. over the 3 axes", err, 0.0, err,
                              100 * EPS, err <= 100 * EPS,
                              f"required {list(J)} kg m^2; round-off, measured <= 1 eps, bound 100 eps"))
        rep = build(mk(hub_model="lumped")).report
        errs = np.abs(np.array(rep["model_inertia_error_rel"]))
        perp = float(max(errs[0], errs[2]))
        out.append(CaseResult(f"{name}_inertia", "lumped hub: axes normal to the panel, max rel error", perp, 0.0, perp,
                              100 * EPS, perp <= 100 * EPS,
                              f"round-off, measured 1 eps, bound 100 eps; Eq. 23 sizes with m L^2/3; model has {np.round(rep['model_inertia_kg_m2'], 1).tolist()}"
                              f" vs {list(J)}: the panel-axis inertia is missing by {errs[1]:.1%}, as a point on the "
                              "panel axis cannot carry it"))
    return out


ALL_CASES = (beam_frequencies, beam_statics, rigid_invariance, rigid_body_conservation,
             flexible_spin_conservation, slider_crank, spherical_beam, spin_up_beam, satellites)


def bdf_cross_check(plots: Path | None, quick: bool) -> list[CaseResult]:
    """Generalised-alpha (1 ms) against scipy's BDF at rtol 1e-9 on the torqued chaser (Table 1 case 1)."""
    from ffr.validation import bdf_crosscheck
    from ffr.models.satellites import build, chaser_spec

    sat = build(chaser_spec(elements=1, omega0_deg_s=(2, 2, 2)))
    sat.system.loads[sat.control_load].vector[3:6] = [20.0, -10.0, 5.0]
    t_end = 0.5 if quick else 2.0
    ga = Simulation(sat.system.compile(), IntegratorSettings(dt=1e-3))
    ga.step(int(round(t_end / 1e-3)))
    bdf = Simulation(sat.system.compile())
    bdf_crosscheck.integrate(bdf, t_end, rtol=1e-9, atol=1e-12)
    tip = sat.panel_tip_nodes["chaser_panel"]
    w_ga, w_bdf = ga.node_velocity(0).angular, bdf.node_velocity(0).angular
    d_ga = ga.R[0].T @ ga.x[tip] - sat.system.nodes[tip].position
    d_bdf = bdf.R[0].T @ bdf.x[tip] - sat.system.nodes[tip].position
    e_w = float(np.linalg.norm(w_ga - w_bdf) / np.linalg.norm(w_bdf))
    e_d = float(np.linalg.norm(d_ga - d_bdf) / np.linalg.norm(d_bdf))
    # Both integrators are deterministic (scipy BDF with fixed rtol/atol). Measured: hub rate 6.3e-7
    # (2 s) / 1.0e-6 (0.5 s, quick), bound 5e-6; tip deflection 4.1e-3 (2 s) / 1.5e-4 (0.5 s): the
    # difference grows as GA's numerical damping of the 229 Hz axial mode accumulates, so the bound
    # is 2e-2 for the full run and 1e-3 for the quick one.
    tol_d = 1e-3 if quick else 2e-2
    return [CaseResult("bdf_cross_check", f"hub rate after {t_end:g} s, |GA - BDF| / |BDF|", e_w, 0.0, e_w, 5e-6,
                       e_w <= 5e-6, "torques (20, -10, 5) N m on the hub from 2 deg/s; GA's second-order step "
                       "error at 1 ms: measured 6.3e-7 (2 s) / 1.0e-6 (0.5 s), bound 5e-6"),
            CaseResult("bdf_cross_check", f"panel tip elastic deflection after {t_end:g} s, rel diff", e_d, 0.0, e_d,
                       tol_d, e_d <= tol_d, "GA's rho_inf = 0.9 damps the unresolved axial (229 Hz) mode; "
                       "the bending response agrees within this: measured 4.1e-3 (2 s) / 1.5e-4 (0.5 s), bound "
                       "2e-2 / 1e-3")]


ALL_CASES = ALL_CASES + (bdf_cross_check,)

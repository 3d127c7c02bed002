"""Time simulation of a compiled multibody model: state, stepping, energies and outputs."""
from __future__ import annotations

import operator
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from ffr.engine.compiled_model import CompiledModel
from ffr.engine.generalized_alpha import (ENERGY_DISSIPATED, ENERGY_ELASTIC, ENERGY_EXTERNAL_WORK, ENERGY_KINETIC,
                                          N_ENERGIES, N_STATS, STAT_FAILURES, StepCounters, StepSettings, StepState,
                                          _apply_prescribed, _external_loads, _update_positions, advance_fields,
                                          alpha_parameters)
from ffr.engine.kernels import assemble, body_deformation, make_work
from ffr.engine.multibody import ModelError, MultibodySystem
from ffr.errors import IntegrationError

# A Simulation's state arrays as a plain tuple in StepState's field order (what advance_fields takes).
_state_fields = operator.attrgetter(*StepState._fields)


@dataclass
class IntegratorSettings:
    dt: float = 1e-3
    rho_inf: float = 0.9
    # Newton stops when the largest velocity correction is below tol [m/s, rad/s]; the energy
    # balance of the satellite models does not change between 1e-10 and 1e-8 (bench/README)
    tol: float = 1e-8
    max_iter: int = 25
    # steps an iteration matrix is reused for (it is rebuilt sooner when Newton slows down)
    jacobian_every: int = 20

    def __post_init__(self) -> None:
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ModelError(f"integrator 'dt'={self.dt!r} must be a positive number of seconds")
        alpha_parameters(self.rho_inf)
        if not self.tol > 0:
            raise ModelError(f"integrator 'tol'={self.tol!r} must be > 0")
        if int(self.max_iter) < 1:
            raise ModelError(f"integrator 'max_iter'={self.max_iter!r} must be >= 1")
        if int(self.jacobian_every) < 1:
            raise ModelError(f"integrator 'jacobian_every'={self.jacobian_every!r} must be >= 1")


@dataclass
class Energies:
    kinetic: float
    elastic: float
    external_work: float
    dissipated: float

    @property
    def total(self) -> float:
        """Kinetic + elastic + dissipated - external work: constant for an exact integration (Eq. 12)."""
        return self.kinetic + self.elastic + self.dissipated - self.external_work

    def as_dict(self) -> dict[str, float]:
        return {"kinetic": self.kinetic, "elastic": self.elastic, "external_work": self.external_work,
                "dissipated": self.dissipated, "total": self.total}


class EquationTerms(NamedTuple):
    """The force vectors (ndof,) and matrices (ndof, ndof) of one evaluation (see Evaluation)."""

    r_int: np.ndarray           #: M wd + g + f_int + f_damp [N, N m]
    f_fol: np.ndarray           #: node-frame (follower) loads in inertial components [N, N m]
    p_damp: float               #: W, power dissipated by structural damping
    M: np.ndarray               #: mass matrix d(r_int)/d(wd)
    Kt: np.ndarray | None       #: tangent stiffness d(r_int - f_fol)/dq (None without want_tangent)
    Ct: np.ndarray | None       #: tangent damping and gyroscopic matrix d(r_int)/dw (None without want_tangent)


class Evaluation(NamedTuple):
    """The equations of motion evaluated at a simulation's current state (Simulation._evaluate)."""

    elastic: float              #: J
    kinetic: float              #: J
    f_ext: np.ndarray           #: (ndof,) inertial applied loads [N, N m]
    terms: EquationTerms


class NodeMotion(NamedTuple):
    """Inertial velocity (or acceleration) of a node: translation then rotation."""

    linear: np.ndarray          #: (3,) m/s (m/s^2)
    angular: np.ndarray         #: (3,) rad/s (rad/s^2), inertial components


@dataclass
class Simulation:
    """Holds the state of a model and advances it with the generalised-alpha stepper."""

    model: CompiledModel
    settings: IntegratorSettings = field(default_factory=IntegratorSettings)
    track_node: int = -1

    def __post_init__(self) -> None:
        m = self.model
        sys = m.system
        self.t = 0.0
        self.x = np.array([n.position for n in sys.nodes], dtype=float)
        self.R = np.array([n.rotation for n in sys.nodes], dtype=float)
        self.eta = np.zeros(m.ndof - m.n_node_slots)
        self.w = np.zeros(m.ndof)
        for n, vel in sys.initial_velocity.items():
            for c in range(6):
                s = m.dofs[n, c]
                self.w[s] = vel[c]
        self.w[m.fixed_slots] = 0.0
        self.wd = np.zeros(m.ndof)
        self.a = np.zeros(m.ndof)
        self.energy = np.zeros(N_ENERGIES)
        self.theta = np.zeros(3)
        self.stats = np.zeros(N_STATS, dtype=np.int64)
        self.jac = np.zeros((m.free.size, 2 * m.bandwidth + 1))
        self.jac_age = np.array([-1], dtype=np.int64)
        self._alpha = alpha_parameters(self.settings.rho_inf)
        # the model's structures as the plain tuples advance_fields takes (cheap to pass each call)
        self._model_fields = tuple(tuple(a) for a in (m.slots, m.body_arrays, m.mass_arrays, m.load_arrays,
                                                      m.presc_arrays))
        self._settings_key = None
        self._settings_fields = ()
        self._refresh_callables(0.0)
        self._initial_acceleration()

    # -- set-up -----------------------------------------------------------------------------
    def _refresh_callables(self, t: float) -> None:
        sys = self.model.system
        ov = self.model.load_arrays.fn_override
        for i in self.model.callable_loads:
            ov[i] = sys.loads[i].function(t)
        pov = self.model.presc_arrays.fn_override
        for i in self.model.callable_prescribed:
            pov[i] = sys.prescribed[i].function(t)

    def _evaluate(self, want_tangent: bool = False, loads: bool = True) -> Evaluation:
        """The equations of motion at the current state (Kt and Ct are None unless want_tangent).

        r_int = M wd + g + f_int + f_damp; loads=False leaves all applied loads out.
        """
        m = self.model
        ndof = m.ndof
        fl_node, fl_val, f_ext = self._loads_now()
        if not loads:
            fl_node, fl_val, f_ext = fl_node[:0], fl_val[:0], np.zeros_like(f_ext)
        work = make_work(m.DM, m.NM)
        r_int = np.zeros(ndof)
        f_fol = np.zeros(ndof)
        mats = []
        coefs = [(1.0, 0.0, 0.0), (0.0, 0.0, 1.0), (0.0, 1.0, 0.0)] if want_tangent else [(1.0, 0.0, 0.0)]
        ev = None
        for cm, cc, ck in coefs:
            S = np.zeros((ndof, ndof))
            ev = assemble(self.x, self.R, self.eta, self.w, self.wd, m.slots, m.body_arrays, m.mass_arrays,
                          fl_node, fl_val, True, cm, cc, ck, r_int, f_fol, S, work)
            mats.append(S)
        while len(mats) < 3:
            mats.append(None)
        M, Kt, Ct = mats
        return Evaluation(elastic=ev.elastic, kinetic=ev.kinetic, f_ext=f_ext,
                          terms=EquationTerms(r_int=r_int, f_fol=f_fol, p_damp=ev.damping_power, M=M, Kt=Kt, Ct=Ct))

    def _loads_now(self):
        m = self.model
        nl = m.load_arrays.node.shape[0]
        f_ext = np.zeros(m.ndof)
        fl_node = np.zeros(nl, dtype=np.int64)
        fl_val = np.zeros((nl, 6))
        nf = _external_loads(self.t, self.R, m.dofs, m.ndof, m.load_arrays, f_ext, fl_node, fl_val)
        return fl_node[:nf], fl_val[:nf], f_ext

    def _initial_acceleration(self) -> None:
        """Consistent start: solve M wd0 = f_ext + f_fol - g - f_int - f_damp on the free slots."""
        m = self.model
        x1, R1 = self.x.copy(), self.R.copy()
        _apply_prescribed(self.t, x1, R1, self.w, self.wd, m.dofs, m.presc_arrays)
        self.x, self.R = x1, R1
        saved = self.wd.copy()
        fr = m.free
        # r_int(wd) is affine in wd: r_int(wd) = M wd + rest, so rest = r_int(wd_presc only)
        self.wd[fr] = 0.0
        ev = self._evaluate()
        self.wd[:] = saved
        rhs = ev.f_ext + ev.terms.f_fol - ev.terms.r_int
        M = ev.terms.M
        if fr.size:
            Mff = M[np.ix_(fr, fr)]
            try:
                self.wd[fr] = np.linalg.solve(Mff, rhs[fr])
            except np.linalg.LinAlgError as exc:
                raise ModelError("the mass matrix is singular on the free coordinates: a free node "
                                 "has no mass or inertia (give it a point mass or a rigid body)") from exc
        self.a[:] = self.wd
        self.energy[:] = 0.0
        self.energy[ENERGY_KINETIC] = ev.kinetic
        self.energy[ENERGY_ELASTIC] = ev.elastic
        self.initial_total = ev.kinetic + ev.elastic

    def solve_static(self, tol: float = 1e-12, max_iter: int = 50) -> int:
        """Static equilibrium under the loads at the current time (Newton on the free coordinates).

        Velocities and accelerations are set to zero; f_int(q) = f_ext + f_fol is solved with the
        analytic tangent. Returns the number of iterations; raises IntegrationError if the largest
        coordinate increment does not fall below `tol` (m or rad).
        """
        m = self.model
        self.w[:] = 0.0
        self.wd[:] = 0.0
        fr = m.free
        for it in range(1, max_iter + 1):
            ev = self._evaluate(True)
            Kt = ev.terms.Kt
            r = ev.terms.r_int - ev.f_ext - ev.terms.f_fol
            dq = np.zeros(m.ndof)
            dq[fr] = np.linalg.solve(Kt[np.ix_(fr, fr)], -r[fr])
            x1, R1, eta1 = self.x.copy(), self.R.copy(), self.eta.copy()
            _update_positions(self.x, self.R, self.eta, dq, 1.0, m.dofs, m.n_node_slots, x1, R1, eta1)
            self.x, self.R, self.eta = x1, R1, eta1
            if np.max(np.abs(dq)) < tol:
                self.energy[ENERGY_ELASTIC] = self._evaluate().elastic
                return it
        raise IntegrationError(f"static equilibrium not reached in {max_iter} Newton iterations")

    # -- stepping ---------------------------------------------------------------------------
    def step(self, nsteps: int = 1) -> None:
        """Advance by nsteps fixed steps."""
        m = self.model
        s = self.settings
        if m.callable_loads or m.callable_prescribed:
            for _ in range(nsteps):
                self._refresh_callables(self.t + s.dt)
                self._advance(1)
        else:
            self._advance(nsteps)

    def step_settings(self) -> StepSettings:
        """The integrator settings as the compiled stepper reads them."""
        s = self.settings
        alpha = self._alpha
        return StepSettings(h=float(s.dt), alpha_m=alpha.alpha_m, alpha_f=alpha.alpha_f, beta=alpha.beta,
                            gamma=alpha.gamma, tol=float(s.tol), max_iter=int(s.max_iter),
                            jacobian_every=int(s.jacobian_every), track_node=int(self.track_node))

    def step_state(self) -> StepState:
        """The state arrays the compiled stepper updates in place (the simulation's own arrays)."""
        return StepState(x=self.x, R=self.R, eta=self.eta, w=self.w, wd=self.wd, a=self.a, energy=self.energy,
                         theta=self.theta, jac=self.jac, jac_age=self.jac_age, stats=self.stats)

    def _advance(self, nsteps: int) -> None:
        s = self.settings
        fails = self.stats[STAT_FAILURES]
        key = (s.dt, s.tol, s.max_iter, s.jacobian_every, self.track_node)
        if key != self._settings_key:
            self._settings_key, self._settings_fields = key, tuple(self.step_settings())
        # generalized_alpha.advance on (step_settings(), step_state(), m.slots, m.body_arrays, ...)
        self.t = advance_fields(int(nsteps), self.t, self._settings_fields, _state_fields(self), *self._model_fields)
        if self.stats[STAT_FAILURES] > fails:
            raise IntegrationError(
                f"Newton iterations did not converge within {s.max_iter} iterations near t={self.t:.6f} s "
                f"(dt={s.dt}); reduce 'dt' or check the model")
        if not (np.all(np.isfinite(self.x)) and np.all(np.isfinite(self.w))):
            raise IntegrationError(f"the state became non-finite near t={self.t:.6f} s")

    def advance_to(self, t_end: float) -> None:
        n = int(round((t_end - self.t) / self.settings.dt))
        if n > 0:
            self.step(n)

    # -- outputs ----------------------------------------------------------------------------
    def energies(self) -> Energies:
        e = self.energy
        return Energies(kinetic=float(e[ENERGY_KINETIC]), elastic=float(e[ENERGY_ELASTIC]),
                        external_work=float(e[ENERGY_EXTERNAL_WORK]), dissipated=float(e[ENERGY_DISSIPATED]))

    def counters(self) -> StepCounters:
        """Steps, Newton iterations, failures and matrix builds since the simulation was made."""
        return StepCounters.of(self.stats)

    def node_velocity(self, node: int) -> NodeMotion:
        d = self.model.dofs[node]
        return NodeMotion(linear=self.w[d[:3]].copy(), angular=self.w[d[3:]].copy())

    def node_acceleration(self, node: int) -> NodeMotion:
        d = self.model.dofs[node]
        return NodeMotion(linear=self.wd[d[:3]].copy(), angular=self.wd[d[3:]].copy())

    def body_deformations(self, body: int) -> np.ndarray:
        """Local deformation vector e_b of a superelement (interface blocks then modes)."""
        eb = self.model.body_arrays
        return body_deformation(self.x, self.R, self.eta, eb.nodes[body], eb.n_nodes[body], eb.frame[body],
                                eb.X[body], eb.S[body], eb.modal_offset[body], eb.n_modes[body]).e

    def angular_momentum(self, about=np.zeros(3)) -> np.ndarray:
        """Inertial angular momentum of all mass elements about a point (for conservation tests)."""
        m = self.model
        p = self._evaluate().terms.M @ self.w
        H = np.zeros(3)
        seen: set[int] = set()
        for n in range(m.n_nodes):
            d = m.dofs[n]
            if int(d[0]) not in seen:
                # a translation slot shared by a spherical joint carries the summed momentum once
                seen.add(int(d[0]))
                H += np.cross(self.x[n] - about, p[d[:3]])
            H += p[d[3:]]
        return H


def rigid_velocity(system: MultibodySystem, omega, about=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0)) -> None:
    """Give every node the velocity of one rigid motion: v = velocity + omega x (x - about)."""
    om = np.asarray(omega, float)
    c = np.asarray(about, float)
    for i, n in enumerate(system.nodes):
        system.set_initial_velocity(i, np.asarray(velocity, float) + np.cross(om, n.position - c), om)


class LinearisedMatrices(NamedTuple):
    """Mass and tangent stiffness of a model linearised at rest (see linearised_matrices)."""

    M: np.ndarray               #: (ndof, ndof) mass matrix on all velocity slots (fixed ones included)
    K: np.ndarray               #: (ndof, ndof) tangent stiffness, symmetrised
    free: np.ndarray            #: (nfree,) int64: the slots that move (the eigenproblem's unknowns)


def linearised_matrices(sim: Simulation) -> LinearisedMatrices:
    """Mass and tangent stiffness at the current configuration, at rest and without loads.

    Velocities and accelerations are set to zero for the evaluation (and restored), so K has no
    spin softening and there is no gyroscopic matrix. The structural eigenproblem is
    K[free, free] phi = omega^2 M[free, free] phi.
    """
    saved = sim.w.copy(), sim.wd.copy()
    sim.w[:] = 0.0
    sim.wd[:] = 0.0
    try:
        terms = sim._evaluate(True, loads=False).terms
    finally:
        sim.w[:], sim.wd[:] = saved
    return LinearisedMatrices(M=terms.M, K=0.5 * (terms.Kt + terms.Kt.T), free=sim.model.free)


def linearised_frequencies_hz(sim: Simulation, drop_below_hz: float = -1.0) -> np.ndarray:
    """Natural frequencies (Hz) of the structure linearised about the current configuration.

    The linearisation is taken at rest: positions as they are, velocities, accelerations and
    loads set to zero, so the result is the undamped structural spectrum (analytic tangent
    stiffness on the free coordinates against the mass matrix) without spin softening or
    gyroscopic coupling. Rigid-body modes come out at 0 Hz to round-off (their eigenvalues are
    ~eps x the largest, i.e. f ~ 1e-8 f_max); with drop_below_hz >= 0, frequencies below
    max(drop_below_hz, 1e-6 f_max) are removed as rigid-body modes.
    """
    import scipy.linalg

    lin = linearised_matrices(sim)
    fr = lin.free
    K = lin.K[np.ix_(fr, fr)]
    Mf = lin.M[np.ix_(fr, fr)]
    lam = scipy.linalg.eigh(K, Mf, eigvals_only=True)
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
    f = np.sort(f)
    if drop_below_hz < 0 or f.size == 0:
        return f
    return f[f >= rigid_mode_threshold_hz(f, drop_below_hz)]


def rigid_mode_threshold_hz(frequencies_hz: np.ndarray, drop_below_hz: float) -> float:
    """Frequencies below max(drop_below_hz, 1e-6 f_max) are rigid-body modes (0 Hz to round-off)."""
    f = np.asarray(frequencies_hz, float)
    return max(float(drop_below_hz), 1e-6 * float(f.max())) if f.size else float(drop_below_hz)

"""The flexible multibody plant behind the closed loop (implements ffr.plant.interface.Plant)."""
from __future__ import annotations

import numpy as np

from ffr.geometry.attitude import quat_from_rotation_matrix
from ffr.plant.interface import HubState
from ffr.models.satellites import SatelliteModel, SatelliteSpec, build
from ffr.models.spacecraft import SpacecraftModel
from ffr.engine.simulation import IntegratorSettings, Simulation
from ffr.errors import PlantError



class FlexiblePlant:
    """A spacecraft model integrated by the generalised-alpha stepper.

    The model is any ``ffr.models.spacecraft.SpacecraftModel`` (from a model file) or a
    ``SatelliteSpec`` (built with ``ffr.models.satellites.build``). The control torque acts on the
    hub node in the hub (body) frame and is held constant over each `advance` call (zero-order
    hold); the integrator sub-steps at `settings.dt` inside it.
    """

    def __init__(self, model: SpacecraftModel | SatelliteSpec, settings: IntegratorSettings | None = None) -> None:
        self.model: SpacecraftModel | SatelliteModel = build(model) if isinstance(model, SatelliteSpec) else model
        self.settings = settings or IntegratorSettings()
        self.sim = Simulation(self.model.system.compile(), self.settings, track_node=self.model.hub_node)
        self._torque_row = self.sim.model.load_arrays.vector[self.model.control_load]
        sys = self.model.system
        hub = self.model.hub_node
        self._hub0 = sys.nodes[hub].position.copy()
        # tip offsets from the hub in the hub frame at t = 0 (the hub frame may start turned)
        self._tip0 = {name: sys.nodes[hub].rotation.T @ (sys.nodes[n].position - self._hub0)
                      for name, n in self.model.panel_tip_nodes.items()}

    @property
    def t(self) -> float:
        return self.sim.t

    def hub_state(self) -> HubState:
        hub = self.model.hub_node
        R = self.sim.R[hub]
        w_N = self.sim.node_velocity(hub).angular
        wd_N = self.sim.node_acceleration(hub).angular
        # d/dt (R^T w) = R^T dw/dt - R^T hat(w) w = R^T dw/dt: body-frame rate and acceleration
        return HubState(t=float(self.sim.t), q_BN=quat_from_rotation_matrix(R), omega_BN_B=R.T @ w_N,
                        omega_dot_BN_B=R.T @ wd_N, theta_pseudo=self.sim.theta.copy())

    def advance(self, torque_B: np.ndarray, duration: float) -> None:
        tq = np.asarray(torque_B, dtype=float).reshape(-1)
        if tq.shape != (3,) or not np.all(np.isfinite(tq)):
            raise PlantError(f"torque_B={torque_B!r} must be three finite values [N m]")
        n = int(round(duration / self.settings.dt))
        if n < 1 or abs(n * self.settings.dt - duration) > 1e-9 * max(1.0, duration):
            raise PlantError(f"duration={duration!r} s must be a positive multiple of the plant step "
                             f"dt={self.settings.dt} s")
        self._torque_row[3:6] = tq
        self.sim.step(n)

    def energy(self) -> dict[str, float]:
        e = self.sim.energies()
        return {"kinetic": e.kinetic, "elastic": e.elastic, "external_work": e.external_work,
                "total": e.total}

    def panel_tips(self) -> dict[str, np.ndarray]:
        """Elastic tip deflection of each appendage in the hub frame [m]:
        R_hub^T (x_tip - x_hub) - R_hub(0)^T (x_tip(0) - x_hub(0))."""
        hub = self.model.hub_node
        R = self.sim.R[hub]
        x_hub = self.sim.x[hub]
        out = {}
        for name, n in self.model.panel_tip_nodes.items():
            out[name] = R.T @ (self.sim.x[n] - x_hub) - self._tip0[name]
        return out

    def tip_positions(self) -> dict[str, np.ndarray]:
        return {name: self.sim.x[n].copy() for name, n in self.model.panel_tip_nodes.items()}

    def tip_velocities(self) -> dict[str, np.ndarray]:
        return {name: self.sim.node_velocity(n).linear for name, n in self.model.panel_tip_nodes.items()}

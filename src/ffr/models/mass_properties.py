"""Mass, centre of mass and inertia of a model, from the mass matrix the integrator uses."""
from __future__ import annotations

from typing import Any

import numpy as np

from ffr.engine.multibody import MultibodySystem


def rigid_fields(system: MultibodySystem, model, about) -> np.ndarray:
    """Velocity fields (ndof x 6) of unit rigid motions: translations along x, y, z, then
    rotations about x, y, z through the point `about` (v = e x (x - about), w = e)."""
    W = np.zeros((model.ndof, 6))
    about = np.asarray(about, float)
    for i in range(3):
        e = np.eye(3)[i]
        for n, node in enumerate(system.nodes):
            d = model.dofs[n]
            W[d[:3], i] = e
            W[d[:3], 3 + i] = np.cross(e, node.position - about)
            W[d[3:], 3 + i] = e
    return W


def inertia_about(system: MultibodySystem, about=(0.0, 0.0, 0.0)) -> np.ndarray:
    """The model's 3x3 inertia tensor about the point `about` (kg m^2, inertial axes at t = 0)."""
    return np.asarray(mass_properties(system, about)["inertia_about_point_kg_m2"])


def mass_properties(system: MultibodySystem, about=(0.0, 0.0, 0.0)) -> dict[str, Any]:
    """Total mass, centre of mass and inertia tensors of `system` at t = 0 (inertial axes).

    With W the unit rigid motions (``rigid_fields``) and M the assembled mass matrix,
    W^T M W = [[m I, -m hat(r)], [m hat(r), I_about]] with r = c - about: the mass m is a
    diagonal entry of the translation block, r is read off the coupling block, and the
    inertia about the centre of mass follows from the parallel-axis theorem,
    I_c = I_about - m (|r|^2 I - r r^T).

    Returns:
        ``mass_kg``, ``centre_of_mass_m`` (inertial), ``inertia_about_point_kg_m2`` (3x3 list, about
        `about`), ``inertia_about_centre_of_mass_kg_m2`` (3x3 list).
    """
    from ffr.engine.simulation import Simulation

    model = system.compile()
    # only the mass matrix is needed; the Simulation constructor would solve for accelerations
    sim = Simulation.__new__(Simulation)
    sim.model = model
    sim.t = 0.0
    sim.x = np.array([n.position for n in system.nodes], float)
    sim.R = np.array([n.rotation for n in system.nodes], float)
    sim.eta = np.zeros(model.ndof - model.n_node_slots)
    sim.w = np.zeros(model.ndof)
    sim.wd = np.zeros(model.ndof)
    M = sim._evaluate().terms.M
    W = rigid_fields(system, model, about)
    translations, rotations = W[:, :3], W[:, 3:]
    I_about = rotations.T @ M @ rotations
    mass = float(np.mean(np.diag(translations.T @ M @ translations)))
    coupling = translations.T @ M @ rotations  # = -m hat(r)
    r = np.array([coupling[1, 2], coupling[2, 0], coupling[0, 1]]) / mass if mass > 0 else np.zeros(3)
    I_c = I_about - mass * (float(r @ r) * np.eye(3) - np.outer(r, r))
    return {
        "mass_kg": mass,
        "centre_of_mass_m": (np.asarray(about, float) + r).tolist(),
        "inertia_about_point_kg_m2": I_about.tolist(),
        "inertia_about_centre_of_mass_kg_m2": I_c.tolist(),
    }

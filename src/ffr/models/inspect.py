"""What a model is: mass properties, the hub part, and its structural modes (``ffr-sim inspect``).

``build_report(model, n_modes)`` reads a `LoadedModel` (any model file or built-in model) and
returns an `InspectReport`: total mass, centre of mass (inertial frame, t = 0), inertia tensors
about the centre of mass and about the reference node, the point masses and rigid bodies on the
reference node alone (the hub part) and the rest, and the first structural modes with their
labels and modal effective masses (``ffr.engine.modal_analysis``). Everything comes from the
assembled mass and stiffness matrices the integrator uses.

The reference node is the model's track node: ``outputs.track_node`` of the file, the satellite
template's hub node, or the loader's default (the first node whose rotation is neither fully
fixed nor prescribed).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ffr.engine.modal_analysis import PARTS, RIGID_MODE_HZ, ModalAnalysis, NodeMasses, analyse_modes, node_masses, \
    rigid_motions
from ffr.engine.simulation import Simulation
from ffr.models import mass_properties as mass_props
from ffr.models.model_file import LoadedModel, read_yaml

DIRECTIONS = ("x", "y", "z", "rx", "ry", "rz")


def reference_reason(model: LoadedModel) -> str:
    """How the model's track node was chosen, in words."""
    try:
        spec = read_yaml(model.source_path)
    except Exception:  # noqa: BLE001 - only for the wording
        spec = {}
    outputs = spec.get("outputs") if isinstance(spec, dict) else None
    if isinstance(outputs, dict) and "track_node" in outputs:
        return "the model's track node (outputs.track_node in the file)"
    if isinstance(spec, dict) and "template" in spec and model.info.get("hub_node") == model.track_node:
        return f"the model's track node (the {spec['template']} template's hub node)"
    return ("the model's track node (the default: the first node whose rotation is neither fully fixed "
            "nor prescribed)")


@dataclass
class MassProperties:
    """Mass, centre of mass and inertia tensors of a model at t = 0 (inertial axes)."""

    mass_kg: np.ndarray                 #: (3,) translational mass along x, y, z (equal unless per-axis masses)
    centre_of_mass_m: np.ndarray        #: (3,)
    inertia_com_kg_m2: np.ndarray       #: (3, 3) about the centre of mass
    principal_com_kg_m2: np.ndarray     #: (3,) principal inertias about the centre of mass, ascending
    principal_axes: np.ndarray          #: (3, 3) columns: the principal axes
    reference_m: np.ndarray             #: (3,) the reference point
    inertia_reference_kg_m2: np.ndarray  #: (3, 3) about the reference point
    isotropic: bool                     #: False when per-axis point masses make the mass depend on direction


def model_mass_properties(sim: Simulation, M: np.ndarray, reference) -> MassProperties:
    """``ffr.models.mass_properties`` (mass, centre of mass, inertia from the mass matrix) plus the
    principal axes and the mass along each axis (per-axis point masses make it differ)."""
    system = sim.model.system
    props = mass_props.mass_properties(system, about=np.asarray(reference, float))
    W = rigid_motions(sim, reference)[:, :3]
    per_axis = np.einsum("ik,ij,jk->k", W, M, W)
    isotropic = bool(np.ptp(per_axis) <= 1e-9 * max(float(np.max(per_axis)), 1e-300))
    Ic = np.asarray(props["inertia_about_centre_of_mass_kg_m2"], float)
    Ic = 0.5 * (Ic + Ic.T)
    lam, vec = np.linalg.eigh(Ic)
    return MassProperties(mass_kg=per_axis, centre_of_mass_m=np.asarray(props["centre_of_mass_m"], float),
                          inertia_com_kg_m2=Ic, principal_com_kg_m2=lam, principal_axes=vec,
                          reference_m=np.asarray(reference, float).copy(),
                          inertia_reference_kg_m2=np.asarray(props["inertia_about_point_kg_m2"], float),
                          isotropic=isotropic)


@dataclass
class InspectReport:
    model: LoadedModel
    sim: Simulation
    reference_node: int
    reference_name: str
    reason: str
    mass: MassProperties
    hub: NodeMasses
    modes: ModalAnalysis
    n_modes: int

    # -- JSON --------------------------------------------------------------------------------
    def as_dict(self) -> dict[str, Any]:
        mp, hub, a = self.mass, self.hub, self.modes
        n = min(self.n_modes, a.frequencies_hz.size)
        rest = mp.inertia_reference_kg_m2 - hub.inertia_kg_m2
        out: dict[str, Any] = {
            "model": self.model.name,
            "description": self.model.description,
            "source": str(self.model.source_path),
            "frame": "inertial axes at t = 0 (the initial configuration)",
            "reference_node": {"name": self.reference_name, "index": self.reference_node,
                               "position_m": mp.reference_m.tolist(), "chosen_as": self.reason},
            "mass_kg": float(np.mean(mp.mass_kg)) if mp.isotropic else None,
            "mass_per_axis_kg": mp.mass_kg.tolist(),
            "mass_isotropic": mp.isotropic,
            "centre_of_mass_m": mp.centre_of_mass_m.tolist(),
            "inertia_about_centre_of_mass_kg_m2": mp.inertia_com_kg_m2.tolist(),
            "principal_inertia_about_centre_of_mass_kg_m2": mp.principal_com_kg_m2.tolist(),
            "principal_axes": mp.principal_axes.T.tolist(),
            "inertia_about_reference_kg_m2": mp.inertia_reference_kg_m2.tolist(),
            "hub_only": None if not hub.names else {
                "items": list(hub.names),
                "mass_per_axis_kg": hub.mass_kg.tolist(),
                "centre_of_mass_m": hub.centre_of_mass_m.tolist(),
                "inertia_about_reference_kg_m2": hub.inertia_kg_m2.tolist(),
                "rest_inertia_about_reference_kg_m2": rest.tolist(),
                "rest_mass_per_axis_kg": (mp.mass_kg - hub.mass_kg).tolist()},
            "modes": {
                "requested": self.n_modes,
                "listed": n,
                "elastic_total": int(a.frequencies_hz.size),
                "rigid_dropped": a.rigid_count,
                "rigid_below_hz": a.rigid_threshold_hz,
                "label_energy": "strain energy of the beam elements (zero for rigid motion)",
                "effective_mass_directions": list(DIRECTIONS),
                "effective_mass_about_m": a.reference_m.tolist(),
                "effective_mass_reference_kg_or_kg_m2": a.rigid_mass.tolist(),
                "list": [{"mode": i + 1, "frequency_hz": float(a.frequencies_hz[i]),
                          "label": a.labels[i].text, **{k: v for k, v in a.labels[i].as_dict().items() if k != "text"},
                          "effective_mass_fraction": a.effective_mass[i].tolist()} for i in range(n)],
                "effective_mass_sum_listed": np.nansum(a.effective_mass[:n], axis=0).tolist(),
                "effective_mass_sum_elastic": np.nansum(a.effective_mass, axis=0).tolist(),
                "effective_mass_rigid_modes": a.effective_mass_rigid.tolist(),
            },
        }
        return out

    # -- text --------------------------------------------------------------------------------
    def text_lines(self) -> list[str]:
        mp, hub, a = self.mass, self.hub, self.modes
        ref = self.reference_name
        lines = [f"{self.model.name}: {self.model.description}".rstrip(": "),
                 f"  file: {self.model.source_path}",
                 f"reference node: {ref} (node {self.reference_node}) at {_vec(mp.reference_m)} m, {self.reason}",
                 "",
                 "mass properties at t = 0, inertial axes, from the assembled mass matrix:"]
        if mp.isotropic:
            lines.append(f"  total mass               {np.mean(mp.mass_kg):.6g} kg")
        else:
            lines.append(f"  mass along x, y, z       {_vec(mp.mass_kg)} kg (per-axis point masses: the mass "
                         "depends on the direction, and so does the centre of mass: the one below divides the first "
                         "moments by the mean mass)")
        lines.append(f"  centre of mass           {_vec(mp.centre_of_mass_m)} m")
        lines += _matrix("  inertia about the centre of mass [kg m^2]", mp.inertia_com_kg_m2)
        lines.append(f"    principal moments {_vec(mp.principal_com_kg_m2)} kg m^2 about the axes "
                     + ", ".join(_vec(v, 3) for v in mp.principal_axes.T))
        lines += _matrix(f"  inertia about {ref} [kg m^2]", mp.inertia_reference_kg_m2)
        if hub.names:
            hm = hub.mass_kg
            mass_txt = f"{hm[0]:.6g} kg" if np.ptp(hm) == 0 else f"{_vec(hm)} kg along x, y, z"
            where = "" if np.allclose(hub.centre_of_mass_m, mp.reference_m, atol=1e-12) else \
                f", centre of mass {_vec(hub.centre_of_mass_m)} m"
            lines += _matrix(f"  hub only (on {ref} alone: {', '.join(hub.names)}): mass {mass_txt}{where}; inertia "
                             f"about {ref} [kg m^2]", hub.inertia_kg_m2)
            lines += _matrix(f"  everything else (appendages, masses elsewhere) about {ref} [kg m^2]",
                             mp.inertia_reference_kg_m2 - hub.inertia_kg_m2)
        else:
            lines.append(f"  hub only: no point mass or rigid body sits on {ref} alone")
        lines.append("")
        n = min(self.n_modes, a.frequencies_hz.size)
        lines.append(f"structural modes, linearised at rest about the initial state: {a.frequencies_hz.size} "
                     f"elastic, {a.rigid_count} rigid-body mode(s) (below {a.rigid_threshold_hz:.3g} Hz) dropped; "
                     f"the first {n}:")
        if n:
            lines.append("  label: where the strain energy lies (share of the named appendage); effective mass: "
                         f"fraction of the mass (x, y, z) and of the inertia about {ref} (rx, ry, rz)")
            head = f"  {'mode':>4} {'f [Hz]':>11}  " + " ".join(f"{d:>5}" for d in DIRECTIONS) + "  label"
            lines.append(head)
            for i in range(n):
                lab = a.labels[i]
                share = f" ({100 * lab.appendage_share:.0f} %)" if lab.appendage and lab.appendage_share < 0.995 else ""
                lines.append(f"  {i + 1:>4} {a.frequencies_hz[i]:>11.6g}  {_fractions(a.effective_mass[i])}  "
                             f"{lab.text}{share}")
            lines.append(f"  {'sum':>4} {'listed':>11}  {_fractions(np.nansum(a.effective_mass[:n], axis=0))}")
            lines.append(f"  {'':>4} {'all elastic':>11}  {_fractions(np.nansum(a.effective_mass, axis=0))}")
            lines.append(f"  {'':>4} {'rigid modes':>11}  {_fractions(a.effective_mass_rigid)}")
            free = [d for d, v in zip(DIRECTIONS, a.effective_mass_rigid) if np.isfinite(v) and v > 1 - 1e-6]
            if free:
                lines.append(f"  the model is free to move along {', '.join(free)}: those belong to the rigid-body "
                             "modes, the elastic modes carry none of them")
        elif not a.frequencies_hz.size:
            lines.append("  (no elastic modes)")
        return lines


def _vec(v, digits: int = 6) -> str:
    return "(" + ", ".join(f"{_clean(x):.{digits}g}" for x in np.asarray(v, float)) + ")"


def _clean(x: float, scale: float = 1.0) -> float:
    return 0.0 if abs(x) < 1e-12 * max(scale, 1e-300) else float(x)


def _matrix(title: str, A: np.ndarray) -> list[str]:
    scale = float(np.max(np.abs(A))) if A.size else 0.0
    rows = [" ".join(f"{_clean(v, scale):>13.6g}" for v in row) for row in A]
    return [title] + [f"    [{r} ]" for r in rows]


def _fractions(v: np.ndarray) -> str:
    return " ".join("    -" if not np.isfinite(x) else f"{max(x, 0.0):5.3f}" for x in v)


def build_report(model: LoadedModel, n_modes: int = 10, drop_below_hz: float = RIGID_MODE_HZ) -> InspectReport:
    """Mass properties and the first n_modes structural modes of a loaded model."""
    sim = model.simulation()
    ref = model.track_node if model.track_node >= 0 else 0
    analysis = analyse_modes(sim, count=n_modes, reference_node=ref, drop_below_hz=drop_below_hz)
    mp = model_mass_properties(sim, analysis.matrices.M, sim.x[ref])
    hub = node_masses(sim, ref)
    return InspectReport(model=model, sim=sim, reference_node=ref, reference_name=model.system.nodes[ref].name,
                         reason=reference_reason(model), mass=mp, hub=hub, modes=analysis, n_modes=int(n_modes))


__all__ = ["InspectReport", "build_report", "reference_reason", "PARTS"]

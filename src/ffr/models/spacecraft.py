"""A spacecraft for the closed loop, from any model file: the hub, the appendage tips, the torque input.

The closed loop needs four things of a model besides its multibody system: the hub node (whose
attitude and rates the sensors measure and on which the control torque acts, in the hub frame),
the appendage tips (whose deflection the runs report), a load slot for the control torque, and an
inertia report. A ``template: satellite`` model file (the built-in ``chaser`` and ``stack``)
states them itself; any other model file gets them by these rules:

1. the hub is the model's tracked node (``outputs.track_node``; by default the first node whose
   rotation is free);
2. the appendage tips are the free ends of the beam bodies: nodes that end exactly one beam body
   and are not the hub (named after the body that ends there);
3. the control torque is a load on the hub in the hub's own frame (a constant of 1 whose vector
   the plant sets at every control period);
4. the scenario's initial body rates turn the whole model rigidly about the hub.

The report gives the model's mass, centre of mass and inertia about the hub (from the mass matrix
the integrator uses), which the summaries and the gain design read.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ffr.engine.multibody import MultibodySystem
from ffr.engine.simulation import rigid_velocity
from ffr.errors import ModelFileError
from ffr.models.model_file import load_model, read_yaml, resolve_model_path
from ffr.models.mass_properties import mass_properties
from ffr.models.satellites import model_inertia
from ffr.schema.scenario import TEMPLATE_OVERRIDES



@dataclass
class SpacecraftModel:
    """A model ready for ``ffr.plant.flexible.FlexiblePlant``.

    Attributes:
        system: the multibody system (not yet compiled), the control load added.
        hub_node: index of the hub node.
        panel_tip_nodes: appendage name -> tip node index.
        control_load: index of the control-torque load (frame ``node``, on the hub).
        report: model facts for the summaries (``model_inertia_kg_m2``, ...).
        name: the model's name; source: its file.
    """

    system: MultibodySystem
    hub_node: int
    panel_tip_nodes: dict[str, int]
    control_load: int
    report: dict[str, Any]
    name: str = ""
    source: str = ""


def _free_beam_ends(system: MultibodySystem, hub: int) -> dict[str, int]:
    """Rule 2: node -> name for nodes that end exactly one beam body and are not the hub."""
    ends: dict[int, list[str]] = {}
    touching: dict[int, int] = {}
    for body in system.bodies:
        for n in body.nodes:
            touching[n] = touching.get(n, 0) + 1
        for n in (body.nodes[0], body.nodes[-1]):
            ends.setdefault(n, []).append(body.name)
    tips: dict[str, int] = {}
    for n, names in ends.items():
        if n != hub and touching.get(n, 0) == 1:
            tips[names[0]] = n
    return dict(sorted(tips.items(), key=lambda item: item[1]))


def spacecraft_from_file(model: str | Path, overrides: dict[str, Any] | None = None,
                         initial_rates_deg_s=(0.0, 0.0, 0.0), beam_inertia: str | None = None,
                         integrator: dict[str, Any] | None = None) -> SpacecraftModel:
    """The spacecraft of a model file (or built-in name) with a scenario's settings applied.

    Args:
        model: a built-in model name or a model file path.
        overrides: ``TEMPLATE_OVERRIDES`` keys given by the scenario (template models only).
        initial_rates_deg_s: hub body rates at t = 0 (rule 4; the template applies them itself).
        beam_inertia: the beam mass matrix (``consistent`` or ``lumped``) when the scenario sets it.
        integrator: integrator settings merged into the file's (they do not change the model).

    Raises:
        ModelFileError: the file is missing or wrong, or a template-only key is given for a model
            that is not built by the satellite template.
    """
    path = resolve_model_path(model)
    overrides = dict(overrides or {})
    rates = [float(v) for v in initial_rates_deg_s]
    file_overrides: dict[str, Any] = {}
    if integrator:
        file_overrides["integrator"] = dict(integrator)
    if beam_inertia is not None:
        file_overrides["inertia"] = beam_inertia
    spec = read_yaml(path)
    if "template" in spec:
        kind = spec.get("model", "chaser")
        for key, value in overrides.items():
            target = TEMPLATE_OVERRIDES[key].get(kind)
            if target is None:
                raise ModelFileError(f"ffr_plant_node.{key} = {value!r} is not allowed for model {kind!r}; "
                                     f"allowed: only with a template: satellite model of kind "
                                     f"{', '.join(TEMPLATE_OVERRIDES[key])}")
            if value is not None:
                file_overrides[target] = value
        file_overrides["initial_rates_deg_s"] = rates
        loaded = load_model(path, file_overrides)
        info = dict(loaded.info)
        hub = int(info.pop("hub_node"))
        tips = {str(k): int(v) for k, v in info.pop("panel_tip_nodes").items()}
        control = int(info.pop("control_load"))
        info.pop("track_node", None)
        return SpacecraftModel(loaded.system, hub, tips, control, info, loaded.name, str(path))
    given = sorted(k for k, v in overrides.items() if v is not None)
    if given:
        raise ModelFileError(f"ffr_plant_node.{given[0]} = {overrides[given[0]]!r} is not allowed for the model "
                             f"file {str(path)!r}; allowed: only with a template: satellite model (chaser, stack); "
                             "write the value into the model file instead")
    loaded = load_model(path, file_overrides)
    system = loaded.system
    hub = loaded.track_node
    tips = _free_beam_ends(system, hub)
    control = system.add_load(hub, torque=[0.0, 0.0, 0.0], frame="node", function=1.0, name="control_torque")
    omega_N = system.nodes[hub].rotation @ np.deg2rad(np.asarray(rates, float))
    rigid_velocity(system, omega_N, about=system.nodes[hub].position)
    props = mass_properties(system, about=system.nodes[hub].position)
    report = {
        "model_inertia_kg_m2": np.diag(props["inertia_about_point_kg_m2"]).tolist(),
        "model_inertia_tensor_kg_m2": np.asarray(props["inertia_about_point_kg_m2"]).tolist(),
        "model_mass_kg": props["mass_kg"],
        "centre_of_mass_m": props["centre_of_mass_m"],
        "inertia_about_centre_of_mass_kg_m2": np.asarray(props["inertia_about_centre_of_mass_kg_m2"]).tolist(),
        "hub_node": system.nodes[hub].name,
        "appendage_tips": {name: system.nodes[n].name for name, n in tips.items()},
        "inertia_option": system.inertia,
    }
    return SpacecraftModel(system, hub, tips, control, report, loaded.name, str(path))


def hub_inertia(system: MultibodySystem, hub: int) -> np.ndarray:
    """The model's 3x3 inertia about the hub node (kg m^2, inertial axes at t = 0)."""
    return model_inertia(system, about=system.nodes[hub].position)

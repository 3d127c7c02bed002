"""The marker scene's geometry (ffr.report.markers, no ROS): appendage node positions and the scene.

Truths: before any motion the nodes are the undeformed beam mesh; the interface nodes (root and tip)
are the integrator's own positions at any time; the exaggeration scales the elastic displacement
about the floating frame's undeformed shape linearly; the scene names what a viewer shows.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from ffr.report.markers import PlantScene, scene
from ffr.scenario.parameters import build_plant, build_scenario, load_parameter_file

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def plant():
    sections = load_parameter_file(ROOT / "params" / "two_panel_sat_detumble_pd.yaml")
    plant, _ = build_plant(build_scenario(sections).plant_config)
    return plant


def test_nodes_before_motion_are_the_undeformed_mesh(plant):
    """At t = 0 each panel's points are its mesh nodes (body axes turned by the body rotation) from
    root to tip, 1 m apart, to round-off."""
    view = PlantScene(plant, np.full(3, 20.0), 10.0)
    system = plant.model.system
    for name, points in view.geometry.node_positions().items():
        body = next(b for b in system.bodies if b.name == name)
        mesh = np.asarray(body.mesh.nodes) @ body.body_rotation.T
        order = np.argsort(np.linalg.norm(mesh - system.nodes[plant.model.hub_node].position, axis=1))
        np.testing.assert_allclose(points, mesh[order], rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(np.diff(points, axis=0), axis=1), 1.0, rtol=1e-12)


def test_tips_exact_and_exaggeration_linear_after_motion(plant):
    """After 4 s under torque the tip point is the tip node's position (1e-12 m: the same numbers), the
    panels have bent (mm), and p(s) = p(0) + s (p(1) - p(0)) for the exaggerated strip."""
    view = PlantScene(plant, np.full(3, 20.0), 10.0)
    for _ in range(4):
        plant.advance(np.array([15.0, -10.0, 5.0]), 1.0)
    geometry = view.geometry
    true, rigid, scaled = geometry.node_positions(1.0), geometry.node_positions(0.0), geometry.node_positions(25.0)
    for name, tip in plant.model.panel_tip_nodes.items():
        np.testing.assert_allclose(true[name][-1], plant.sim.x[tip], rtol=0, atol=1e-12)
        bend = np.max(np.linalg.norm(true[name] - rigid[name], axis=1))
        assert 1e-4 < bend < 0.5  # a real deflection, and small against the 6 m panel
        np.testing.assert_allclose(scaled[name], rigid[name] + 25.0 * (true[name] - rigid[name]), rtol=0,
                                   atol=1e-9)
    markers = view.markers(np.array([0.0, 0.0, 0.0, 1.0]), np.array([20.0, 0.0, 0.0]))
    by_ns = {(m.ns, m.id): m for m in markers}
    assert {"hub", "body_axes", "reference_axes", "torque", "panel_nodes", "panels", "labels"} == {ns for ns, _ in by_ns}
    assert "deflection x10" in by_ns[("labels", 1)].text
    # a torque at the limit is drawn red (saturated), below it yellow
    assert by_ns[("torque", 0)].color[1] < 0.5
    calm = scene(0.0, np.zeros(3), np.array([0, 0, 0, 1.0]), None, np.array([1.0, 0, 0]), np.full(3, 20.0),
                 {}, {}, {}, 10.0, 1.0)
    assert {m.ns for m in calm} == {"hub", "body_axes", "torque", "labels"}  # no reference: no ghost axes
    assert next(m for m in calm if m.ns == "torque").color[1] > 0.5

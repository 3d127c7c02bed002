"""The items a multibody system is made of: nodes, superelements, masses, loads, prescribed motions.

Plain records filled by ``ffr.engine.multibody.MultibodySystem`` and read by
``ffr.engine.compiled_model.compile_system``; they live apart from both so that neither needs
the other's module.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ffr.engine.beam_mesh import BeamMesh
from ffr.engine.time_functions import TimeFunction


@dataclass
class Node:
    name: str
    position: np.ndarray
    rotation: np.ndarray


@dataclass
class SuperelementData:
    """A Craig-Bampton superelement: K, M on [6 per interface node, k modes] in body axes."""

    name: str
    nodes: list[int]
    frame: int
    K: np.ndarray
    M: np.ndarray
    n_modes: int
    body_rotation: np.ndarray
    damping: np.ndarray
    inertia: str
    modal_offset: int = 0
    mesh: BeamMesh | None = None
    transform: np.ndarray | None = None


@dataclass
class MassData:
    """A constant mass matrix on node velocity blocks, carried by the frame of node `nodes[frame]`."""

    name: str
    nodes: list[int]
    frame: int
    M: np.ndarray
    frame_offset: np.ndarray
    quadratic: bool
    n_modes: int = 0
    modal_offset: int = 0


@dataclass
class LoadData:
    name: str
    node: int
    vector: np.ndarray
    frame: str
    function: TimeFunction
    window: tuple[float, float]


@dataclass
class PrescribedData:
    node: int
    kind: str  # "translation" or "rotation"
    component: int
    axis: np.ndarray
    function: TimeFunction

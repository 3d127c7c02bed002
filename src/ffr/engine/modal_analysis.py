"""Structural modes of a model: labels from where the strain energy lies, modal effective masses,
mode shapes for plots, and the masses on one node (a model's hub part).

Everything is read from the model linearised at rest about its initial configuration
(``simulation.linearised_matrices``), the same eigenproblem as ``linearised_frequencies_hz`` and
``ffr-sim modes``: K phi = omega^2 M phi on the free coordinates, phi mass-normalised.

Labels. A mode's strain energy 1/2 phi^T K phi is split over the beam elements of every
superelement (the Craig-Bampton basis T gives the displacement of every mesh node) and, within
each element, into the four uncoupled parts of the beam stiffness: axial (u_x), torsion (r_x),
bending in the element's local x-y plane (u_y, r_z; E Iz) and in its local x-z plane (u_z, r_y;
E Iy). Strain energy rather than kinetic energy because it is zero for rigid motion: a free or
hinged structure moves its hub and appendages rigidly in every elastic mode, and that motion would
put kinetic energy on the hub and call a panel's bending "axial" or "translation". Strain energy
sits only where the structure deforms, it sums exactly to omega^2 / 2 over the elements, and the
element stiffness has no coupling between the four parts, so the split is exact. The label names
the dominant kind (bending = both planes together, torsion, axial), the appendage that carries
most of the energy (bodies joined through nodes other than the reference node), and, for
bending of a straight appendage, the global plane of the motion and the axis it moves along.

Repeated frequencies (a square beam bends at the same frequency in two planes) make the
eigenvectors of a pair any orthonormal mix of the two; the pair is turned within itself so that
each mode carries its energy in one part and one appendage where the structure allows it (this
leaves the frequencies, the mass normalisation and the pair's summed effective mass unchanged).

Effective mass. For the rigid motion r_k of the whole model (unit translation along k, or unit
rotation about axis k through the reference point), mode i participates with L_ik = phi_i^T M r_k
(free coordinates) and has the effective mass L_ik^2, reported as a fraction of r_k^T M r_k, the
model's mass (or its inertia about the reference point). The model is taken as it is: along a
direction the model is free to move in, the rigid-body modes carry all of it and every elastic
mode none; along a constrained direction (a clamped root, a hub fixed in translation) the elastic
modes share it and their fractions add up to at most 1 (mass on fixed coordinates never moves).
"""
from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ffr.engine.beam_element import beam_stiffness
from ffr.engine.simulation import Simulation, linearised_matrices, rigid_mode_threshold_hz

#: frequencies below max(this, 1e-6 f_max) are rigid-body modes (as ``ffr-sim modes``)
RIGID_MODE_HZ = 1e-6
#: modes whose frequencies differ by less than this (relative) are treated as one repeated frequency
REPEATED_REL = 1e-6
#: parts of a beam element's strain energy, with their local DOFs (node 1 then node 2)
PARTS = ("axial", "torsion", "bending_xy", "bending_xz", "other")
_PART_DOFS = (np.array([0, 6]), np.array([3, 9]), np.array([1, 5, 7, 11]), np.array([2, 4, 8, 10]))
_AXES = "xyz"
#: a direction within ~5 degrees of a global axis is named by the axis
_AXIS_COS = 0.996


# -- rigid motions and the masses on one node ----------------------------------------------------
def rigid_motions(sim: Simulation, about) -> np.ndarray:
    """(ndof, 6): velocity-slot vectors of unit rigid motions: translations along x, y, z, then
    rotations about x, y, z through the point `about` (v = e x (x - about), w = e; no modal part)."""
    m = sim.model
    p = np.asarray(about, float).reshape(3)
    W = np.zeros((m.ndof, 6))
    for n in range(m.n_nodes):
        d = m.dofs[n]
        for k in range(3):
            e = np.eye(3)[k]
            W[d[:3], k] = e
            W[d[:3], 3 + k] = np.cross(e, sim.x[n] - p)
            W[d[3:], 3 + k] = e
    return W


@dataclass
class NodeMasses:
    """The point masses and rigid bodies attached to one node alone (the hub part of a model)."""

    node: int
    names: list[str]
    mass_kg: np.ndarray                 #: (3,) along x, y, z
    inertia_kg_m2: np.ndarray           #: (3, 3) about the node, inertial axes at t = 0
    centre_of_mass_m: np.ndarray        #: (3,) inertial (the node, unless a rigid body has an offset)


def node_masses(sim: Simulation, node: int) -> NodeMasses:
    """Sum of the mass elements that sit on `node` alone (add_point_mass / add_rigid_body there)."""
    system = sim.model.system
    names, M6 = [], np.zeros((6, 6))
    for item in system.masses:
        if list(item.nodes) != [node] or item.n_modes:
            continue
        C = sim.R[node] @ item.frame_offset.T
        B = np.zeros((6, 6))
        B[:3, :3] = C
        B[3:, 3:] = C
        M6 += B @ item.M[:6, :6] @ B.T
        names.append(item.name)
    m = float(np.mean(np.diag(M6[:3, :3])))
    # the coupling block is -m hat(c) for a centre of mass at c from the node (rigid-body offset)
    c = np.array([M6[1, 5], M6[2, 3], M6[0, 4]]) / m if m > 0 else np.zeros(3)
    return NodeMasses(node=node, names=names, mass_kg=np.diag(M6[:3, :3]).copy(),
                      inertia_kg_m2=0.5 * (M6[3:, 3:] + M6[3:, 3:].T), centre_of_mass_m=sim.x[node] + c)


# -- appendages ----------------------------------------------------------------------------------
@dataclass
class Appendage:
    name: str
    bodies: list[int]


def _group_name(names: list[str]) -> str:
    """A readable name for bodies of one chain: their common prefix without a numbering suffix
    ('envisat_panel_el1'..'el5' -> 'envisat_panel', 'beam_1'..'beam_20' -> 'beam')."""
    if len(names) == 1:
        prefix = names[0]
    else:
        prefix = names[0]
        for n in names[1:]:
            while not n.startswith(prefix):
                prefix = prefix[:-1]
    stem = re.sub(r"([_\-. ]+(el|elem|element|e|seg|segment)?\d*|\d+)$", "", prefix)
    if stem:
        return stem
    return names[0] if len(names) == 1 else f"{names[0]}..{names[-1]}"


def appendages(system, reference_node: int) -> list[Appendage]:
    """Bodies grouped into appendages: bodies that share a node other than the reference node
    (or whose nodes are joined by a spherical joint) belong together."""
    nb = len(system.bodies)
    parent = list(range(nb))

    def find(i: int) -> int:
        while parent[i] != i:
            parent[i] = parent[parent[i]]
            i = parent[i]
        return i

    def root_node(n: int) -> int:
        while n in system.position_master:
            n = system.position_master[n]
        return n

    owner: dict[int, int] = {}
    for b, body in enumerate(system.bodies):
        for n in body.nodes:
            if n == reference_node:
                continue
            key = root_node(n)
            if key == root_node(reference_node) and key != n:
                continue
            if key in owner:
                parent[find(b)] = find(owner[key])
            else:
                owner[key] = b
    groups: dict[int, list[int]] = {}
    for b in range(nb):
        groups.setdefault(find(b), []).append(b)
    out = [Appendage(_group_name([system.bodies[b].name for b in g]), g) for g in groups.values()]
    seen: dict[str, int] = {}
    for a in out:  # keep names unique
        if a.name in seen:
            seen[a.name] += 1
            a.name = f"{a.name}#{seen[a.name]}"
        else:
            seen[a.name] = 1
    return out


# -- element strain energies ---------------------------------------------------------------------
@dataclass
class _Element:
    body: int
    appendage: int
    mesh_dofs: np.ndarray | None        #: (12,) rows of the body's mesh vector (None: whole body, no mesh)
    to_local: np.ndarray | None         #: (12, 12) body axes -> element axes
    k: np.ndarray                       #: (12, 12) local stiffness (or the body's K_CB without a mesh)
    axes: np.ndarray | None             #: (3, 3) columns e_x, e_y, e_z in inertial axes


def _elements(sim: Simulation, groups: list[Appendage]) -> list[_Element]:
    system = sim.model.system
    app_of = {b: a for a, g in enumerate(groups) for b in g.bodies}
    out = []
    for b, body in enumerate(system.bodies):
        mesh, T = body.mesh, body.transform
        if mesh is None or T is None:
            out.append(_Element(b, app_of[b], None, None, body.K, None))
            continue
        C0 = body.body_rotation
        rot = mesh.element_rotations()
        lengths = mesh.element_lengths()
        for e in range(mesh.n_elements):
            i, j = mesh.elements[e]
            dofs = np.concatenate([6 * i + np.arange(6), 6 * j + np.arange(6)])
            Rt = np.kron(np.eye(4), rot[e].T)
            out.append(_Element(b, app_of[b], dofs, Rt, beam_stiffness(mesh.sections[e], lengths[e]),
                                C0 @ rot[e]))
    return out


def body_vectors(sim: Simulation, body: int, phi: np.ndarray) -> np.ndarray:
    """(6 n + k, m): a body's reduced vector [u, theta per interface node in body axes, eta] of the
    velocity-slot vectors phi (ndof, m) of small motions."""
    m = sim.model
    bd = m.system.bodies[body]
    C0 = bd.body_rotation
    rows = []
    for n in bd.nodes:
        d = m.dofs[n]
        rows.append(C0.T @ phi[d[:3]])
        rows.append(C0.T @ phi[d[3:]])
    start = m.n_node_slots + bd.modal_offset
    rows.append(phi[start:start + bd.n_modes])
    return np.vstack(rows)


def _local_vectors(sim: Simulation, elements: list[_Element], phi: np.ndarray) -> list[np.ndarray]:
    """Per element: (12, m) local DOFs of each mode (or the body's reduced vector without a mesh)."""
    system = sim.model.system
    cache: dict[int, np.ndarray] = {}
    out = []
    for el in elements:
        if el.body not in cache:
            r = body_vectors(sim, el.body, phi)
            T = system.bodies[el.body].transform
            cache[el.body] = r if el.mesh_dofs is None else T @ r
        u = cache[el.body]
        out.append(u if el.mesh_dofs is None else el.to_local @ u[el.mesh_dofs])
    return out


def _part_energies(elements: list[_Element], local: list[np.ndarray]) -> np.ndarray:
    """(n_elements, len(PARTS), m): strain energy of each part of each element in each mode."""
    m = local[0].shape[1] if local else 0
    E = np.zeros((len(elements), len(PARTS), m))
    for i, (el, g) in enumerate(zip(elements, local)):
        if el.mesh_dofs is None:
            E[i, 4] = 0.5 * np.einsum("im,ij,jm->m", g, el.k, g)
            continue
        for p, idx in enumerate(_PART_DOFS):
            gp = g[idx]
            E[i, p] = 0.5 * np.einsum("im,ij,jm->m", gp, el.k[np.ix_(idx, idx)], gp)
    return E


def _part_forms(elements: list[_Element], local: list[np.ndarray], n_groups: int) -> np.ndarray:
    """(n_groups, len(PARTS), m, m): bilinear strain-energy forms per appendage and part."""
    m = local[0].shape[1] if local else 0
    F = np.zeros((n_groups, len(PARTS), m, m))
    for el, g in zip(elements, local):
        if el.mesh_dofs is None:
            F[el.appendage, 4] += 0.5 * g.T @ el.k @ g
            continue
        for p, idx in enumerate(_PART_DOFS):
            gp = g[idx]
            F[el.appendage, p] += 0.5 * gp.T @ el.k[np.ix_(idx, idx)] @ gp
    return F


# -- labels --------------------------------------------------------------------------------------
@dataclass
class ModeLabel:
    """What a mode is, from where its strain energy lies (see the module docstring)."""

    text: str
    kind: str                           #: bending | torsion | axial | other | none
    appendage: str                      #: the appendage with most of the strain energy (and any with half as much)
    appendage_share: float              #: their fraction of the mode's strain energy
    parts: dict[str, float]             #: fraction of the strain energy in each part, whole model
    direction: list[float] | None       #: bending: the motion's direction; torsion/axial: the axis
    plane: str | None                   #: bending of a straight appendage: the global plane ('x-z'), if it is one
    local_plane: str | None             #: bending: the element plane with most energy ('x-y' or 'x-z')

    def as_dict(self) -> dict:
        return {"text": self.text, "kind": self.kind, "appendage": self.appendage,
                "appendage_share": self.appendage_share, "parts": dict(self.parts),
                "direction": self.direction, "plane": self.plane, "local_plane": self.local_plane}


def _top_direction(T: np.ndarray) -> np.ndarray:
    lam, vec = np.linalg.eigh(0.5 * (T + T.T))
    v = vec[:, -1]
    k = int(np.argmax(np.abs(v)))
    return v if v[k] >= 0 else -v


def axis_words(v: np.ndarray) -> str:
    """'x', 'y' or 'z' for a direction within ~5 degrees of a global axis, else the components."""
    v = np.asarray(v, float)
    k = int(np.argmax(np.abs(v)))
    if abs(v[k]) >= _AXIS_COS * np.linalg.norm(v):
        return _AXES[k]
    v = v / np.linalg.norm(v)
    return "(" + ", ".join(f"{round(float(c), 2) + 0.0:.2f}" for c in v) + ")"


def plane_words(a: np.ndarray, d: np.ndarray) -> str | None:
    """The global plane ('x-y', 'x-z', 'y-z') spanned by two directions, if it is one."""
    n = np.cross(a, d)
    nn = np.linalg.norm(n)
    if nn < 1e-9:
        return None
    n = n / nn
    k = int(np.argmax(np.abs(n)))
    if abs(n[k]) < _AXIS_COS:
        return None
    return "-".join(c for i, c in enumerate(_AXES) if i != k)


def _label(E: np.ndarray, elements: list[_Element], groups: list[Appendage]) -> ModeLabel:
    """Label of one mode from its element part energies E (n_elements, len(PARTS))."""
    total = float(E.sum())
    if not total > 0:
        return ModeLabel("no strain energy", "none", "", 0.0, {p: 0.0 for p in PARTS}, None, None, None)
    part = E.sum(axis=0) / total
    parts = {p: float(v) for p, v in zip(PARTS, part)}
    kinds = {"bending": part[2] + part[3], "torsion": part[1], "axial": part[0], "other": part[4]}
    kind = max(kinds, key=kinds.get)
    per_app = np.zeros(len(groups))
    for el, e in zip(elements, E):
        per_app[el.appendage] += e.sum()
    # the appendage with most of the energy, and those with at least half as much (two equal
    # panels share a symmetric or antisymmetric mode), largest first, at most three
    ranked = [int(i) for i in np.argsort(-per_app, kind="stable")]
    chosen = [i for i in ranked[:3] if per_app[i] >= 0.5 * per_app[ranked[0]]]
    names = [groups[i].name for i in chosen]
    name = names[0] if len(names) == 1 else ", ".join(names[:-1]) + " and " + names[-1]
    share = float(per_app[chosen].sum() / total)
    mine = [(el, e) for el, e in zip(elements, E) if el.appendage in chosen and el.axes is not None]
    if kind == "other" or not mine:
        return ModeLabel(f"elastic mode of {name} (superelement without a beam mesh)", "other", name, share,
                         parts, None, None, None)
    Tax = sum(e.sum() * np.outer(el.axes[:, 0], el.axes[:, 0]) for el, e in mine)
    axis = _top_direction(Tax)
    all_axes = [el.axes[:, 0] for el in elements if el.appendage in chosen and el.axes is not None]
    straight = all(abs(float(x @ axis)) > 0.999 for x in all_axes)
    if kind == "bending":
        Tb = sum(e[2] * np.outer(el.axes[:, 1], el.axes[:, 1]) + e[3] * np.outer(el.axes[:, 2], el.axes[:, 2])
                 for el, e in mine)
        d = _top_direction(Tb)
        exy = sum(e[2] for _, e in mine)
        exz = sum(e[3] for _, e in mine)
        local = "x-y" if exy >= exz else "x-z"
        plane = plane_words(axis, d) if straight else None
        if plane is not None:
            text = f"bending in the {plane} plane of {name}, moves along {axis_words(d)}"
        elif straight:
            text = f"bending of {name}, moves along {axis_words(d)} (across its axis {axis_words(axis)})"
        else:
            text = f"bending of {name} (local {local} planes), moves mostly along {axis_words(d)}"
        return ModeLabel(text, kind, name, share, parts, d.tolist(), plane, local)
    word = "about" if kind == "torsion" else "along"
    where = axis_words(axis) if straight else f"{axis_words(axis)} (mean element axis)"
    return ModeLabel(f"{kind} of {name}, {word} {where}", kind, name, share, parts, axis.tolist(), None, None)


# -- the analysis -------------------------------------------------------------------------------
@dataclass
class ModalAnalysis:
    """The structural modes of a model and what they are (see the module docstring)."""

    frequencies_hz: np.ndarray          #: (n,) the elastic modes, ascending
    shapes: np.ndarray                  #: (ndof, n) their mass-normalised velocity-slot vectors
    rigid_count: int                    #: rigid-body (zero-frequency) modes dropped
    rigid_threshold_hz: float           #: frequencies below this were rigid-body modes
    labels: list[ModeLabel]             #: labels of the first `labelled` modes
    reference_node: int
    reference_m: np.ndarray             #: (3,) the point rotations are taken about
    rigid_mass: np.ndarray              #: (6,) r_k^T M r_k: mass along x, y, z [kg], inertia about x, y, z [kg m^2]
    effective_mass: np.ndarray          #: (n, 6) modal effective masses as fractions of rigid_mass
    effective_mass_rigid: np.ndarray    #: (6,) the fraction the rigid-body modes carry
    energy_check: np.ndarray = field(default_factory=lambda: np.zeros(0))  #: (labelled,) element energies / (omega^2/2)
    appendages: list[Appendage] = field(default_factory=list)
    matrices: object = None             #: the LinearisedMatrices

    @property
    def labelled(self) -> int:
        return len(self.labels)


def _clusters(f: np.ndarray) -> list[list[int]]:
    out: list[list[int]] = []
    for i, v in enumerate(f):
        if out and abs(v - f[out[-1][-1]]) <= REPEATED_REL * max(abs(v), 1e-300):
            out[-1].append(i)
        else:
            out.append([i])
    return out


def analyse_modes(sim: Simulation, count: int | None = None, reference_node: int | None = None,
                  drop_below_hz: float = RIGID_MODE_HZ) -> ModalAnalysis:
    """Elastic modes of the model linearised at rest, the first `count` (all if None) labelled.

    reference_node (default: the simulation's track node, else node 0) is the point the rotational
    effective masses are taken about and the node that separates appendages.
    """
    lin = linearised_matrices(sim)
    fr = lin.free
    ndof = sim.model.ndof
    ref = reference_node if reference_node is not None else (sim.track_node if sim.track_node >= 0 else 0)
    x_ref = sim.x[ref].copy()
    if fr.size:
        lam, vec = scipy.linalg.eigh(lin.K[np.ix_(fr, fr)], lin.M[np.ix_(fr, fr)])
    else:
        lam, vec = np.zeros(0), np.zeros((0, 0))
    f_all = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
    order = np.argsort(f_all, kind="stable")
    f_all, vec = f_all[order], vec[:, order]
    threshold = rigid_mode_threshold_hz(f_all, drop_below_hz)
    rigid = f_all < threshold
    phi_all = np.zeros((ndof, f_all.size))
    phi_all[fr] = vec
    f = f_all[~rigid]
    phi = phi_all[:, ~rigid]
    n = f.size
    n_lab = n if count is None else min(int(count), n)

    groups = appendages(sim.model.system, ref)
    elements = _elements(sim, groups)
    # turn repeated frequencies within themselves (only those that reach into the labelled modes)
    for c in _clusters(f):
        if len(c) < 2 or c[0] >= n_lab or not elements:
            continue
        local = _local_vectors(sim, elements, phi[:, c])
        F = _part_forms(elements, local, len(groups))
        weights = 1.0 + np.arange(F.shape[0] * F.shape[1], dtype=float).reshape(F.shape[:2])
        B = np.einsum("ap,apij->ij", weights, F)
        _, Q = np.linalg.eigh(0.5 * (B + B.T))
        rotated = phi[:, c] @ Q
        # keep the frequency order where the pair's frequencies differ beyond round-off
        rq = np.einsum("im,ij,jm->m", rotated[fr], lin.K[np.ix_(fr, fr)], rotated[fr])
        if rq.max() - rq.min() > 1e-9 * abs(rq.max()):
            rotated = rotated[:, np.argsort(rq, kind="stable")]
        phi[:, c] = rotated

    labels: list[ModeLabel] = []
    check = np.zeros(n_lab)
    if n_lab and elements:
        local = _local_vectors(sim, elements, phi[:, :n_lab])
        E = _part_energies(elements, local)
        for i in range(n_lab):
            labels.append(_label(E[:, :, i], elements, groups))
            check[i] = E[:, :, i].sum() / (0.5 * (2.0 * np.pi * f[i]) ** 2)
    elif n_lab:
        labels = [ModeLabel("elastic mode (no superelement)", "other", "", 0.0, {p: 0.0 for p in PARTS},
                            None, None, None) for _ in range(n_lab)]

    # participation L = phi^T (M r)_free: a constrained coordinate moves with the rigid motion as
    # a base does, so its coupling to the free ones counts (base excitation); the fractions of
    # all modes together are 1 - (Schur complement of M on the constrained coordinates)/(r^T M r)
    W = rigid_motions(sim, x_ref)
    MW = lin.M @ W
    rigid_mass = np.einsum("ik,ik->k", W, MW)
    with np.errstate(divide="ignore", invalid="ignore"):
        denom = np.where(rigid_mass > 0, rigid_mass, np.nan)
        eff = (phi[fr].T @ MW[fr]) ** 2 / denom
        eff_rigid = np.sum((phi_all[fr][:, rigid].T @ MW[fr]) ** 2, axis=0) / denom
    return ModalAnalysis(frequencies_hz=f, shapes=phi, rigid_count=int(rigid.sum()), rigid_threshold_hz=threshold,
                         labels=labels, reference_node=ref, reference_m=x_ref, rigid_mass=rigid_mass,
                         effective_mass=eff, effective_mass_rigid=eff_rigid, energy_check=check,
                         appendages=groups, matrices=lin)


# -- mode shapes ----------------------------------------------------------------------------------
@dataclass
class ModeShape:
    """Undeformed points and their displacement in one mode (inertial axes), for plots."""

    points: np.ndarray                  #: (np, 3) undeformed positions [m]: every node and mesh node
    displacement: np.ndarray            #: (np, 3) the mode's translation at each point (mass-normalised)
    rotation: np.ndarray                #: (np, 3) the mode's small rotation at each point
    lines: list[tuple[int, int]]        #: point pairs joined by a beam element or a rigid link
    normals: np.ndarray                 #: (np, 3) a unit vector across the section (element e_y), 0 off beams
    mass_points: list[int]              #: points that carry a point mass or rigid body


def mode_shape(sim: Simulation, phi: np.ndarray) -> ModeShape:
    """Geometry of one mode (phi: (ndof,) velocity-slot vector): the model's nodes plus the interior
    nodes of every beam mesh, displaced by the Craig-Bampton basis."""
    m = sim.model
    system = m.system
    pts = [sim.x[n].copy() for n in range(m.n_nodes)]
    disp = [phi[m.dofs[n, :3]].copy() for n in range(m.n_nodes)]
    rot = [phi[m.dofs[n, 3:]].copy() for n in range(m.n_nodes)]
    normals = [np.zeros(3) for _ in range(m.n_nodes)]
    lines: list[tuple[int, int]] = []
    for b, body in enumerate(system.bodies):
        mesh, T = body.mesh, body.transform
        if mesh is None or T is None:
            for i in range(len(body.nodes) - 1):
                lines.append((body.nodes[i], body.nodes[i + 1]))
            continue
        C0 = body.body_rotation
        u = (T @ body_vectors(sim, b, phi[:, None]))[:, 0].reshape(-1, 6)
        X = mesh.nodes @ C0.T
        index = {}
        links = []
        for j, node in enumerate(body.nodes):
            # interface nodes are the model's nodes (matched by position); a beam end offset from
            # its node (a rigid link) is the mesh node nearest to it, joined to it by a line
            dist = np.linalg.norm(X - sim.x[node], axis=1)
            k = int(np.argmin(dist))
            if dist[k] <= 1e-9 * max(1.0, float(np.max(np.abs(X)))):
                index.setdefault(k, node)
            else:
                links.append((node, k))
        for k in range(mesh.n_nodes):
            if k not in index:
                index[k] = len(pts)
                pts.append(X[k])
                disp.append(C0 @ u[k, :3])
                rot.append(C0 @ u[k, 3:])
                normals.append(np.zeros(3))
        lines.extend((node, index[k]) for node, k in links)
        rots = mesh.element_rotations()
        for e, (i, j) in enumerate(mesh.elements):
            lines.append((index[int(i)], index[int(j)]))
            for k in (int(i), int(j)):
                if not np.any(normals[index[k]]):
                    normals[index[k]] = C0 @ rots[e][:, 1]
    mass_points = sorted({item.nodes[0] for item in system.masses if len(item.nodes) == 1})
    return ModeShape(points=np.array(pts), displacement=np.array(disp), rotation=np.array(rot), lines=lines,
                     normals=np.array(normals), mass_points=mass_points)

"""Turn a MultibodySystem into the padded arrays the compiled kernels read.

The arrays travel to the numba kernels as the NamedTuples below (numba takes NamedTuples of
arrays as arguments of compiled functions and reads their fields by name at no cost). Shapes use
nb superelements, nm mass elements, nl loads, np prescribed motions, NM the largest number of
nodes of one element and DM the largest local size (6 per node plus the body's modes); rows of
shorter elements are padded (node index -1, zero matrices).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ffr.engine.model_items import MassData
from ffr.errors import ModelError

if TYPE_CHECKING:
    from ffr.engine.multibody import MultibodySystem


class SlotLayout(NamedTuple):
    """Where each coordinate lives in the velocity vector, and the sizes of the kernels' scratch."""

    dofs: np.ndarray            #: (nn, 6) int64: velocity slot of node n's v_x, v_y, v_z, w_x, w_y, w_z
    n_node_slots: int           #: slots of the nodes; modal coordinate i has slot n_node_slots + i
    free: np.ndarray            #: (nfree,) int64: the slots the integrator solves for
    prescribed_slots: np.ndarray  #: (ns,) int64: slots driven by a prescribed motion
    band_order: np.ndarray      #: (nfree,) int64: band_order[k] = position in `free` of banded unknown k
    bandwidth: int              #: half-bandwidth of the reordered iteration matrix
    max_local_size: int         #: DM: largest 6 * nodes + modes of one element
    max_element_nodes: int      #: NM: largest node count of one element


class BodyArrays(NamedTuple):
    """The Craig-Bampton superelements (elastic and damping forces), padded to NM nodes, DM rows."""

    nodes: np.ndarray           #: (nb, NM) int64: interface node indices, -1 past n_nodes
    n_nodes: np.ndarray         #: (nb,) int64: interface nodes of each body
    frame: np.ndarray           #: (nb,) int64: position in `nodes` of the node carrying the floating frame
    X: np.ndarray               #: (nb, NM, 3) m: undeformed interface node positions in body axes
    S: np.ndarray               #: (nb, NM, 3, 3): constant offsets C_b0^T R_j0 of each node's axes
    K: np.ndarray               #: (nb, DM, DM): reduced stiffness on [6 per node, modes] (N/m, N m/rad, ...)
    D: np.ndarray               #: (nb, DM, DM): reduced damping, same rows (N s/m, ...)
    modal_offset: np.ndarray    #: (nb,) int64: first modal coordinate of the body in eta
    n_modes: np.ndarray         #: (nb,) int64: kept fixed-interface modes k
    damped: np.ndarray          #: (nb,) bool: D has a non-zero entry


class MassArrays(NamedTuple):
    """The mass elements (inertia and quadratic velocity forces), padded to NM nodes, DM rows.

    Every superelement's own reduced mass is one of them (after the model's point masses and
    rigid bodies), carried by the body's floating frame.
    """

    nodes: np.ndarray           #: (nm, NM) int64: node indices, -1 past n_nodes
    n_nodes: np.ndarray         #: (nm,) int64
    frame: np.ndarray           #: (nm,) int64: position in `nodes` of the node whose frame carries M
    S: np.ndarray               #: (nm, 3, 3): constant offset of the mass frame from that node's axes
    M: np.ndarray               #: (nm, DM, DM): constant local mass matrix (kg, kg m, kg m^2)
    modal_offset: np.ndarray    #: (nm,) int64: first modal coordinate in eta
    n_modes: np.ndarray         #: (nm,) int64
    quadratic: np.ndarray       #: (nm,) bool: with quadratic velocity (gyroscopic, centrifugal) terms


class LoadArrays(NamedTuple):
    """Applied loads: load q is fn(t) * vector on node `node`, inside its time window."""

    node: np.ndarray            #: (nl,) int64
    frame: np.ndarray           #: (nl,) int64: 0 inertial components, 1 node frame (follower load)
    vector: np.ndarray          #: (nl, 6): force [N] then torque [N m]; written in place for control torques
    fn_kind: np.ndarray         #: (nl,) int64: time function code (time_functions.KIND_*; -1 callable)
    fn_params: np.ndarray       #: (nl, 6): time function parameters
    fn_override: np.ndarray     #: (nl, 3): (f, f', f'') of a callable function, refreshed each step
    window: np.ndarray          #: (nl, 2) s: the load acts for window[0] <= t < window[1]


class PrescribedArrays(NamedTuple):
    """Prescribed motions: a translation component x0 + f(t), or a rotation exp(f(t) axis) R0."""

    motion: np.ndarray          #: (np,) int64: 0 translation, 1 rotation
    node: np.ndarray            #: (np,) int64
    component: np.ndarray       #: (np,) int64: translation component 0..2
    axis: np.ndarray            #: (np, 3): inertial rotation axis (unit)
    x0: np.ndarray              #: (np,) m: x_c(0) - f(0) of a translation
    R0: np.ndarray              #: (np, 3, 3): exp(-f(0) axis) R(0) of a rotation
    fn_kind: np.ndarray         #: (np,) int64: time function code (-1 callable)
    fn_params: np.ndarray       #: (np, 6)
    fn_override: np.ndarray     #: (np, 3): (f, f', f'') of a callable function, refreshed each step


@dataclass
class CompiledModel:
    """Arrays for kernels.assemble / generalized_alpha.advance, plus the slot bookkeeping."""

    system: MultibodySystem
    n_nodes: int
    n_node_slots: int
    ndof: int
    dofs: np.ndarray
    free: np.ndarray
    fixed_slots: np.ndarray
    presc_slots: np.ndarray
    slots: SlotLayout
    body_arrays: BodyArrays
    mass_arrays: MassArrays
    load_arrays: LoadArrays
    presc_arrays: PrescribedArrays
    callable_loads: list[int]
    callable_prescribed: list[int]
    DM: int = 6
    NM: int = 1
    band_order: np.ndarray | None = None
    bandwidth: int = 0

    def slot(self, node: int, component: int) -> int:
        return int(self.dofs[node, component])


def _pad_int(rows: list[list[int]], width: int) -> np.ndarray:
    out = -np.ones((max(len(rows), 0), max(width, 1)), dtype=np.int64)
    for i, r in enumerate(rows):
        out[i, :len(r)] = r
    return out


def compile_system(sys: MultibodySystem) -> CompiledModel:
    nn = len(sys.nodes)
    if nn == 0:
        raise ModelError("the model has no nodes")
    # velocity slots: translations may be shared (spherical joints), rotations never are
    dofs = np.zeros((nn, 6), dtype=np.int64)
    nxt = 0
    for n in range(nn):
        if n in sys.position_master:
            continue
        dofs[n, 0:3] = np.arange(nxt, nxt + 3)
        nxt += 3
    for n in range(nn):
        m = n
        while m in sys.position_master:
            m = sys.position_master[m]
        if m != n:
            dofs[n, 0:3] = dofs[m, 0:3]
        dofs[n, 3:6] = np.arange(nxt, nxt + 3)
        nxt += 3
    n_node_slots = nxt
    n_modes = sum(b.n_modes for b in sys.bodies)
    ndof = n_node_slots + n_modes

    fixed = {int(dofs[n, c]) for (n, c) in sys.fixed}
    presc = set()
    for p in sys.prescribed:
        if p.kind == "translation":
            presc.add(int(dofs[p.node, p.component]))
        else:
            presc.update(int(s) for s in dofs[p.node, 3:6])
    clash = fixed & presc
    if clash:
        raise ModelError(f"velocity slots {sorted(clash)} are both fixed and prescribed")
    rot_presc_nodes = [p.node for p in sys.prescribed if p.kind == "rotation"]
    if len(set(rot_presc_nodes)) != len(rot_presc_nodes):
        raise ModelError("a node's rotation can be prescribed only once")
    free = np.array([s for s in range(ndof) if s not in fixed and s not in presc], dtype=np.int64)

    # superelements
    nb = len(sys.bodies)
    NM = max([len(b.nodes) for b in sys.bodies] + [len(m.nodes) for m in sys.masses] + [1])
    DM = max([6 * len(b.nodes) + b.n_modes for b in sys.bodies] + [6 * NM])
    eb_nodes = _pad_int([b.nodes for b in sys.bodies], NM) if nb else np.zeros((0, NM), np.int64)
    eb_nn = np.array([len(b.nodes) for b in sys.bodies], dtype=np.int64)
    eb_frame = np.array([b.frame for b in sys.bodies], dtype=np.int64)
    eb_X = np.zeros((nb, NM, 3))
    eb_S = np.zeros((nb, NM, 3, 3))
    eb_K = np.zeros((nb, DM, DM))
    eb_D = np.zeros((nb, DM, DM))
    eb_moff = np.array([b.modal_offset for b in sys.bodies], dtype=np.int64)
    eb_k = np.array([b.n_modes for b in sys.bodies], dtype=np.int64)
    eb_damped = np.array([bool(np.any(b.damping != 0.0)) for b in sys.bodies], dtype=np.bool_)
    masses: list[MassData] = list(sys.masses)
    for i, b in enumerate(sys.bodies):
        C0 = b.body_rotation
        for j, n in enumerate(b.nodes):
            eb_X[i, j] = C0.T @ sys.nodes[n].position
            eb_S[i, j] = C0.T @ sys.nodes[n].rotation
        D = 6 * len(b.nodes) + b.n_modes
        eb_K[i, :D, :D] = b.K
        eb_D[i, :D, :D] = b.damping
        # the body's reduced mass rides on its floating frame
        masses.append(MassData(f"{b.name}.mass", b.nodes, b.frame, b.M,
                               C0.T @ sys.nodes[b.nodes[b.frame]].rotation,
                               quadratic=b.inertia == "consistent", n_modes=b.n_modes,
                               modal_offset=b.modal_offset))
    nm = len(masses)
    me_nodes = _pad_int([m.nodes for m in masses], NM) if nm else np.zeros((0, NM), np.int64)
    me_nn = np.array([len(m.nodes) for m in masses], dtype=np.int64)
    me_frame = np.array([m.frame for m in masses], dtype=np.int64)
    me_S = np.zeros((nm, 3, 3))
    me_M = np.zeros((nm, DM, DM))
    me_moff = np.array([m.modal_offset for m in masses], dtype=np.int64)
    me_k = np.array([m.n_modes for m in masses], dtype=np.int64)
    me_quad = np.array([m.quadratic for m in masses], dtype=np.bool_)
    for i, m in enumerate(masses):
        me_S[i] = m.frame_offset
        D = 6 * len(m.nodes) + m.n_modes
        me_M[i, :D, :D] = m.M

    # loads
    nl = len(sys.loads)
    ld_node = np.array([l.node for l in sys.loads], dtype=np.int64)
    ld_frame = np.array([0 if l.frame == "inertial" else 1 for l in sys.loads], dtype=np.int64)
    ld_vec = np.array([l.vector for l in sys.loads]).reshape(nl, 6)
    ld_kind = np.zeros(nl, dtype=np.int64)
    ld_par = np.zeros((nl, 6))
    ld_override = np.zeros((nl, 3))
    ld_win = np.zeros((nl, 2))
    callable_loads = []
    for i, l in enumerate(sys.loads):
        ld_kind[i], ld_par[i] = l.function.row()
        if ld_kind[i] < 0:
            callable_loads.append(i)
        ld_win[i] = l.window

    npres = len(sys.prescribed)
    pe_type = np.array([0 if p.kind == "translation" else 1 for p in sys.prescribed], dtype=np.int64)
    pe_node = np.array([p.node for p in sys.prescribed], dtype=np.int64)
    pe_comp = np.array([p.component for p in sys.prescribed], dtype=np.int64)
    pe_axis = np.array([p.axis for p in sys.prescribed]).reshape(npres, 3)
    pe_x0 = np.array([sys.nodes[p.node].position[p.component] if p.kind == "translation" else 0.0
                      for p in sys.prescribed])
    pe_R0 = np.array([sys.nodes[p.node].rotation for p in sys.prescribed]).reshape(npres, 3, 3)
    pe_kind = np.zeros(npres, dtype=np.int64)
    pe_par = np.zeros((npres, 6))
    pe_override = np.zeros((npres, 3))
    callable_prescribed = []
    for i, p in enumerate(sys.prescribed):
        pe_kind[i], pe_par[i] = p.function.row()
        if pe_kind[i] < 0:
            callable_prescribed.append(i)
        # the prescribed value at t = 0 defines the start; store x0 so that x(t) = x0 + f(t) - f(0)
        f0 = p.function(0.0).value
        if p.kind == "translation":
            pe_x0[i] -= f0
        else:
            from ffr.geometry.rotations import expm_so3
            pe_R0[i] = expm_so3(-p.axis * f0) @ pe_R0[i]

    couplings = []
    for b in range(nb):
        couplings.append(np.concatenate([dofs[n] for n in sys.bodies[b].nodes]
                                        + [n_node_slots + eb_moff[b] + np.arange(eb_k[b])]))
    for mm in masses:
        couplings.append(np.concatenate([dofs[n] for n in mm.nodes]
                                        + [n_node_slots + mm.modal_offset + np.arange(mm.n_modes)]))
    for ld in sys.loads:
        couplings.append(dofs[ld.node])
    from ffr.engine.banded import band_ordering
    band_order, bandwidth = band_ordering(free, couplings)

    fixed_slots = np.array(sorted(fixed), dtype=np.int64)
    presc_slots = np.array(sorted(presc), dtype=np.int64)
    return CompiledModel(
        system=sys, n_nodes=nn, n_node_slots=n_node_slots, ndof=ndof, dofs=dofs, free=free,
        fixed_slots=fixed_slots, presc_slots=presc_slots,
        slots=SlotLayout(dofs=dofs, n_node_slots=n_node_slots, free=free, prescribed_slots=presc_slots,
                         band_order=band_order, bandwidth=int(bandwidth), max_local_size=DM,
                         max_element_nodes=NM),
        body_arrays=BodyArrays(nodes=eb_nodes, n_nodes=eb_nn, frame=eb_frame, X=eb_X, S=eb_S, K=eb_K, D=eb_D,
                               modal_offset=eb_moff, n_modes=eb_k, damped=eb_damped),
        DM=DM, NM=NM, band_order=band_order, bandwidth=bandwidth,
        mass_arrays=MassArrays(nodes=me_nodes, n_nodes=me_nn, frame=me_frame, S=me_S, M=me_M,
                               modal_offset=me_moff, n_modes=me_k, quadratic=me_quad),
        load_arrays=LoadArrays(node=ld_node, frame=ld_frame, vector=ld_vec, fn_kind=ld_kind, fn_params=ld_par,
                               fn_override=ld_override, window=ld_win),
        presc_arrays=PrescribedArrays(motion=pe_type, node=pe_node, component=pe_comp, axis=pe_axis, x0=pe_x0,
                                      R0=pe_R0, fn_kind=pe_kind, fn_params=pe_par, fn_override=pe_override),
        callable_loads=callable_loads, callable_prescribed=callable_prescribed,
    )

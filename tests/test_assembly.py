"""Assembly of TITOP blocks (chains and trees) against the monolithic FE model.

The reference is :class:`lmi_codesign.models.fe.FrameModel`, which assembles the physical mass
and stiffness matrices directly (no component modes, no ports, no loop closure), and rigid-body
mechanics evaluated by hand.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from lmi_codesign.errors import ChannelError, ModelError
from lmi_codesign.models.assembly import Assembly, build_chain
from lmi_codesign.models.fe import FrameModel, planar_rotation
from lmi_codesign.models.piezo import PiezoPatch
from lmi_codesign.models.ports import DOWNSTREAM, UPSTREAM, Port, Substructure
from lmi_codesign.models.rigid import (Payload, RigidHub, hub_block, kinematic_transport,
                                       payload_block, rigid_mass_matrix)
from lmi_codesign.models.titop import BeamSegment, TitopOptions, titop_segment
from lmi_codesign.systems import System, connect

L, EA, EI, RHO_A = 4.06, 4.448e6, 9660.0, 2.737 / 4.06
SEG = BeamSegment(L, EA, EI, RHO_A, (PiezoPatch(0.0),), 6, patch_stiffness=True,
                  patch_mass=True)
FULL = TitopOptions(modes=None, damping=0.0)
AX = ("x", "y", "t")


def titop_freqs(sys):
    lam = sys.poles()
    return np.sort(np.abs(lam[lam.imag > 0])) / (2 * np.pi)


def chain(n, clamped=False, payload=60.0, opts=FULL):
    segs = [titop_segment(SEG, opts, f"s{i + 1}") for i in range(n)]
    return build_chain(hub_block(RigidHub(), clamped=clamped), segs,
                       payload_block(Payload(payload)))


def fe_chain(n, clamped=False, payload=60.0, nodes_out=None):
    fm = FrameModel()
    g = fm.add_rigid_body(500.0, 250.0, (0.0, 0.0))
    node = fm.add_node((0.0, 1.0))
    fm.link(node, g)
    if clamped:
        fm.fix(g)
    for _ in range(n):
        beam = fm.add_beam(node, 0.0, SEG.mesh())
        if nodes_out is not None:
            nodes_out.append(beam)
        node = beam[-1]
    fm.add_mass(node, np.diag([payload, payload, 0.0]))
    return fm


@pytest.mark.parametrize("n,clamped", [(1, False), (3, False), (3, True)])
def test_chained_titop_poles_equal_monolithic_fe_poles(n, clamped):
    f_titop = titop_freqs(chain(n, clamped).build())
    f_fe, n_rigid = fe_chain(n, clamped).frequencies()
    assert n_rigid == (0 if clamped else 3)
    assert f_titop.size == f_fe.size            # all FE modes kept: same number of flexible modes
    np.testing.assert_allclose(f_titop, f_fe, rtol=1e-7)


def test_chained_titop_transfers_equal_monolithic_fe_transfers():
    # hub torque -> hub angular acceleration, patch 1 voltage -> its charge (validates the
    # charge row Q = Phi_v' eta + C_S v), tip force -> tip acceleration; undamped, off resonance
    sysm = chain(3).build({"T": "hub.W_ext[t]", "v1": "s1.v1", "Fy": "payload.W_ext[y]"},
                          {"aG": "hub.a_G[t]", "Q1": "s1.Q1", "ay": "s3.a_Q[y]"})
    beams = []
    fm = fe_chain(3, nodes_out=beams)
    K, M, T = fm.matrices()
    patch = SEG.patches[0]
    mesh = SEG.mesh()

    def unit(node, comp):
        e = np.zeros(T.shape[0])
        e[fm.dof(node, comp)] = 1.0
        return T.T @ e
    g, tip = 0, beams[-1][-1]
    b = patch.actuation_gain * (unit(beams[0][mesh.node_at(patch.end)], 2)
                                - unit(beams[0][mesh.node_at(patch.start)], 2))
    F = np.column_stack([unit(g, 2), b, unit(tip, 1)])
    O = np.vstack([unit(g, 2), b, unit(tip, 1)])
    for f_hz in (0.2, 1.1, 3.7, 9.0):
        w = 2 * np.pi * f_hz
        X = O @ np.linalg.solve(K - w**2 * M, F)
        fe = np.vstack([-w**2 * X[0], X[1], -w**2 * X[2]])
        fe[1, 1] += patch.blocked_capacitance
        got = sysm.evaluate(1j * w)
        assert np.abs(got.imag).max() < 1e-9 * np.abs(got).max()
        for r in range(3):   # per output row (different units)
            np.testing.assert_allclose(got.real[r], fe[r], rtol=1e-7,
                                       atol=1e-9 * np.abs(fe[r]).max())


@settings(max_examples=12, deadline=None)
@given(n=st.integers(1, 3), angles=st.lists(st.floats(-3.0, 3.0), min_size=3, max_size=3),
       length=st.floats(0.5, 6.0), payload=st.floats(1.0, 100.0), clamped=st.booleans())
def test_random_planar_chains_match_monolithic_fe(n, angles, length, payload, clamped):
    seg = BeamSegment(length, EA, EI, RHO_A, n_elements=4)
    blocks = [titop_segment(seg, FULL, f"s{i + 1}") for i in range(n)]
    asm = build_chain(hub_block(RigidHub(), clamped=clamped), blocks,
                      payload_block(Payload(payload)), angles=angles[:n])
    fm = FrameModel()
    g = fm.add_rigid_body(500.0, 250.0, (0.0, 0.0))
    node = fm.add_node((0.0, 1.0))
    fm.link(node, g)
    if clamped:
        fm.fix(g)
    total = 0.0
    for a in angles[:n]:
        total += a
        node = fm.add_beam(node, total, seg.mesh())[-1]
    fm.add_mass(node, np.diag([payload, payload, 0.0]))
    np.testing.assert_allclose(asm.port_position(f"s{n}.Q"), fm.positions[node], atol=1e-12)
    f_fe, _ = fm.frequencies()
    np.testing.assert_allclose(titop_freqs(asm.build()), f_fe, rtol=1e-6)


def tree_models():
    """Hub with two appendages: 2 segments along +x at P1, 1 segment at -2 rad at P2."""
    hub = RigidHub(500.0, 250.0, ((0.0, 1.0), (0.5, -1.0)))
    angle_b = -2.0
    off_b = (0.2, 0.1)
    asm = Assembly("tree")
    asm.add(hub_block(hub))
    for name in ("a1", "a2", "b1"):
        asm.add(titop_segment(SEG, FULL, name))
    asm.add(payload_block(Payload(40.0), "pa"))
    asm.add(payload_block(Payload(10.0, inertia=3.0, offset=off_b), "pb"))
    asm.connect("hub.P1", "a1.P").connect("a1.Q", "a2.P").connect("a2.Q", "pa.P")
    asm.connect("hub.P2", "b1.P", angle=angle_b).connect("b1.Q", "pb.P")
    fm = FrameModel()
    g = fm.add_rigid_body(500.0, 250.0, (0.0, 0.0))
    p1, p2 = fm.add_node((0.0, 1.0)), fm.add_node((0.5, -1.0))
    fm.link(p1, g)
    fm.link(p2, g)
    na = fm.add_beam(fm.add_beam(p1, 0.0, SEG.mesh())[-1], 0.0, SEG.mesh())[-1]
    fm.add_mass(na, np.diag([40.0, 40.0, 0.0]))
    nb = fm.add_beam(p2, angle_b, SEG.mesh())[-1]
    R = planar_rotation(angle_b)[:2, :2]
    fm.add_mass(nb, rigid_mass_matrix(10.0, 3.0, R @ np.array(off_b)))
    return asm, fm, g


def test_tree_assembly_poles_equal_monolithic_fe_poles():
    asm, fm, _ = tree_models()
    f_titop = titop_freqs(asm.build())
    f_fe, n_rigid = fm.frequencies()
    assert n_rigid == 3
    np.testing.assert_allclose(f_titop, f_fe, rtol=1e-7)


def test_tree_dc_inverse_dynamics_at_G_is_the_rigid_mass_matrix():
    asm, fm, g = tree_models()
    sysm = asm.build({f"W[{a}]": f"hub.W_ext[{a}]" for a in AX},
                     {f"a[{a}]": f"hub.a_G[{a}]" for a in AX})
    M_titop = np.linalg.inv(sysm.dcgain())
    # reference: project the FE mass matrix on the rigid motions about G (u_k = tau_kG u_G)
    K, M, T = fm.matrices()
    _, free = fm._transform()
    Phi = np.zeros((M.shape[0], 3))
    for col, node in enumerate(free):
        Phi[3 * col:3 * col + 3] = kinematic_transport(fm.positions[node] - fm.positions[g])
    np.testing.assert_allclose(K @ Phi, 0, atol=1e-6 * np.abs(K).max())   # really rigid
    np.testing.assert_allclose(M_titop, Phi.T @ M @ Phi, rtol=1e-9, atol=1e-8)


def test_relative_displacement_of_a_bent_chain_matches_fe_statics():
    # L-shaped cantilever: s1 along x, s2 turned by +90 deg; unit tip wrench in the s2 frame
    segs = [titop_segment(SEG, TitopOptions(modes=2), f"s{i + 1}") for i in range(2)]
    asm = build_chain(hub_block(RigidHub(), clamped=True), segs, payload_block(Payload(1.0)),
                      angles=[0.0, np.pi / 2])
    rel = asm.relative_displacement("s2.Q")
    np.testing.assert_allclose(asm.port_position("s2.Q"), [L, 1.0 + L], atol=1e-12)
    sysm = asm.build({f"F[{a}]": f"payload.W_ext[{a}]" for a in AX},
                     {f"d[{a}]": rel[i] for i, a in enumerate(AX)})
    fm = FrameModel()
    g = fm.add_rigid_body(500.0, 250.0, (0.0, 0.0))
    p = fm.add_node((0.0, 1.0))
    fm.link(p, g)
    fm.fix(g)
    tip = fm.add_beam(fm.add_beam(p, 0.0, SEG.mesh())[-1], np.pi / 2, SEG.mesh())[-1]
    K, _, T = fm.matrices()
    R = planar_rotation(np.pi / 2)
    rows = [fm.dof(tip, c) for c in range(3)]
    flex = T[rows, :]                     # tip DOFs in terms of the independent DOFs
    C_fe = flex @ np.linalg.solve(K, flex.T) @ R  # global displacement per local tip wrench
    np.testing.assert_allclose(sysm.dcgain(), C_fe, rtol=1e-8, atol=1e-14)


def test_hub_block_is_rigid_body_mechanics():
    hub = RigidHub(500.0, 250.0, ((0.0, 1.0),))
    b = hub_block(hub).system
    W = np.array([1.0, -2.0, 3.0])
    F1 = np.array([0.5, 0.25, -1.0])
    out = b.D @ np.concatenate([W, F1])
    # the force F1 at P = (0, 1) adds the torque r x F = 0 * 0.25 - 1 * 0.5 at G
    tot = W + F1 + np.array([0.0, 0.0, -0.5])
    aG = tot / np.array([500.0, 500.0, 250.0])
    np.testing.assert_allclose(out[:3], aG, rtol=1e-14)
    np.testing.assert_allclose(out[3:], [aG[0] - aG[2], aG[1], aG[2]], rtol=1e-14)


@pytest.mark.parametrize("mass", [60.0, 63.0, 70.0])
def test_payload_lfr_closes_to_the_payload_inverse_dynamics(mass):
    pay = Payload(mass, inertia=2.0, offset=(0.3, -0.2))
    blk = payload_block(pay, mass_range=(60.0, 70.0))
    par = blk.metadata["parameter"]
    assert (par.nominal, par.scale, len(par.inputs)) == (65.0, 5.0, 2)
    closed = connect(blk.system, par.block(blk.metadata["delta"]))
    direct = payload_block(pay).system
    np.testing.assert_allclose(closed.D, direct.D, rtol=1e-13, atol=1e-13)
    # and the direct block is -tau' diag(m, m, J) tau
    np.testing.assert_allclose(direct.D[:, :3], -rigid_mass_matrix(mass, 2.0, (0.3, -0.2)),
                               rtol=1e-14)


def test_payload_mass_outside_range_or_bad_range_raises():
    with pytest.raises(ModelError, match="outside"):
        payload_block(Payload(75.0), mass_range=(60.0, 70.0))
    with pytest.raises(ModelError, match="range"):
        payload_block(Payload(65.0), mass_range=(70.0, 60.0))
    with pytest.raises(ModelError, match="mass"):
        Payload(0.0)
    with pytest.raises(ModelError, match="mass"):
        RigidHub(mass=-1.0)
    with pytest.raises(ModelError, match="inertia"):
        RigidHub(inertia=0.0)


def small_asm():
    asm = Assembly("t")
    asm.add(hub_block(RigidHub()))
    asm.add(titop_segment(SEG, TitopOptions(modes=2), "s1"))
    asm.add(titop_segment(SEG, TitopOptions(modes=2), "s2"))
    asm.add(payload_block(Payload(60.0)))
    return asm


def test_incompatible_ports_raise_model_error():
    asm = small_asm()
    with pytest.raises(ModelError, match="incompatible"):
        asm.connect("hub.P1", "s1.Q")          # downstream to downstream
    with pytest.raises(ModelError, match="incompatible"):
        asm.connect("s1.P", "s2.P")            # upstream to upstream
    asm.connect("hub.P1", "s1.P")
    with pytest.raises(ModelError, match="already connected"):
        asm.connect("hub.P1", "s2.P")
    asm.connect("s1.Q", "s2.P")
    with pytest.raises(ModelError, match="already has a parent"):
        asm.connect("s2.Q", "s1.P")
    two = Substructure(System([], [], [], np.zeros((2, 2)), ["b.a[0]", "b.a[1]"],
                              ["b.W[0]", "b.W[1]"], [], "b"),
                       (Port("P", UPSTREAM, ("b.a[0]", "b.a[1]"), ("b.W[0]", "b.W[1]")),))
    asm.add(two)
    with pytest.raises(ModelError, match="components"):
        asm.connect("s2.Q", "b.P")


def test_loops_and_unknown_names_raise():
    asm = Assembly("loop")
    for n in ("s1", "s2"):
        asm.add(titop_segment(SEG, TitopOptions(modes=2), n))
    asm.connect("s1.Q", "s2.P")
    with pytest.raises(ModelError, match="loop"):
        asm.connect("s2.Q", "s1.P")
    with pytest.raises(ChannelError, match="no block"):
        asm.connect("s9.Q", "s1.P")
    with pytest.raises(ChannelError, match="no port"):
        asm.connect("s2.R", "s1.P")
    with pytest.raises(ChannelError, match="already exists"):
        asm.add(titop_segment(SEG, TitopOptions(modes=2), "s1"))
    with pytest.raises(ChannelError, match="not a block input"):
        asm.build({"F": "s2.nothing"})
    with pytest.raises(ChannelError, match="not a block output"):
        asm.build(outputs={"y": "s2.W_Q[x]"})


def test_ill_posed_interconnection_raises_model_error():
    hub = hub_block(RigidHub(1.0, 1.0, ((0.0, 0.0),)))
    neg = Substructure(System([], [], [], np.eye(3), [f"n.a_P[{a}]" for a in AX],
                              [f"n.W_P[{a}]" for a in AX], [], "n"),
                       (Port("P", UPSTREAM, [f"n.a_P[{a}]" for a in AX],
                             [f"n.W_P[{a}]" for a in AX]),))
    asm = Assembly("neg").add(hub).add(neg)
    asm.connect("hub.P1", "n.P")         # a "negative mass" equal to the hub's: total mass 0
    with pytest.raises(ModelError, match="not well posed"):
        asm.build()


def test_ports_reject_inconsistent_definitions():
    with pytest.raises(ModelError, match="kind"):
        Port("P", "sideways", ("a",), ("w",))
    with pytest.raises(ModelError, match="as many"):
        Port("P", DOWNSTREAM, ("a", "b"), ("w",))
    sysm = System([], [], [], np.zeros((1, 1)), ["a"], ["w"], [], "blk")
    with pytest.raises(ChannelError, match="must be an output"):
        Substructure(sysm, (Port("Q", DOWNSTREAM, ("a",), ("w",)),))

"""Named systems and interconnections against python-control (frequency responses)."""

from __future__ import annotations

import control
import numpy as np
import pytest

from lmi_codesign.errors import ChannelError, DimensionError
from lmi_codesign.plants import Plant, PlantParameter
from lmi_codesign.systems import System, append, connect, feedback, series, static_gain

W = np.array([0.0, 0.3, 1.0, 7.0, 100.0])


def _rand(seed: int, n: int, m: int, p: int, name: str = "", stable: bool = True,
          ins=None, outs=None) -> System:
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, n))
    if stable:
        A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    return System(A, rng.standard_normal((n, m)), rng.standard_normal((p, n)),
                  rng.standard_normal((p, m)), ins, outs, None, name)


def _resp(sys) -> np.ndarray:
    if isinstance(sys, System):
        return sys.freqresp(W)
    return np.stack([np.atleast_2d(sys(1j * w)) for w in W])


def test_to_and_from_control_keep_names():
    s = _rand(0, 3, 2, 1, "G", ins=["a", "b"], outs=["y"])
    c = s.to_control()
    assert list(c.input_labels) == ["a", "b"] and list(c.output_labels) == ["y"]
    back = System.from_control(c)
    assert back.inputs == ("a", "b") and back.outputs == ("y",) and back.name == "G"
    assert np.array_equal(back.A, s.A)
    tf = control.tf([1.0], [1.0, 2.0])
    assert System.from_control(tf).n_states == 1


def test_from_control_rejects_discrete_time():
    with pytest.raises(DimensionError, match="continuous-time"):
        System.from_control(control.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.1))


def test_plant_closed_loop_matches_control_lft():
    rng = np.random.default_rng(2)
    n, nw, nu, nz, ny = 4, 2, 2, 3, 2
    A = rng.standard_normal((n, n)) - 2 * np.eye(n)
    plant = Plant.from_matrices(A, rng.standard_normal((n, nw)), rng.standard_normal((n, nu)),
                                rng.standard_normal((nz, n)), rng.standard_normal((ny, n)),
                                rng.standard_normal((nz, nw)), rng.standard_normal((nz, nu)),
                                rng.standard_normal((ny, nw)), 0.2 * rng.standard_normal((ny, nu)))
    K = _rand(3, 2, ny, nu, "K", ins=plant.y, outs=plant.u)
    K = System(K.A, K.B, K.C, 0.3 * K.D, K.inputs, K.outputs, name="K")
    cl = plant.closed_loop(K)
    ref = plant.system.to_control().lft(K.to_control(), nu=nu, ny=ny)
    assert np.allclose(_resp(cl), _resp(ref), rtol=1e-9, atol=1e-9)
    assert cl.inputs == plant.w and cl.outputs == plant.z


def test_closed_loop_with_partial_controller():
    plant = Plant.from_matrices(-np.eye(2), [[1.0], [0.0]], [[0.0, 1.0], [1.0, 0.0]],
                                [[1.0, 1.0]], [[1.0, 0.0], [0.0, 1.0]])
    K = static_gain([[2.0]], [plant.y[1]], [plant.u[0]])
    full = static_gain([[0.0, 2.0], [0.0, 0.0]], plant.y, plant.u)
    assert np.allclose(_resp(plant.closed_loop(K)), _resp(plant.closed_loop(full)))
    with pytest.raises(ChannelError):
        plant.closed_loop(static_gain([[1.0]], ["nope"], [plant.u[0]]))


def test_series_matches_control():
    g1 = _rand(4, 3, 2, 2, "G1", outs=["m1", "m2"])
    g2 = _rand(5, 2, 2, 1, "G2", ins=["m1", "m2"])
    ours = series(g1, g2)
    ref = control.series(g1.to_control(), g2.to_control())
    assert np.allclose(_resp(ours), _resp(ref), rtol=1e-10, atol=1e-10)


@pytest.mark.parametrize("sign", [-1.0, 1.0])
def test_feedback_matches_control(sign):
    g = _rand(6, 3, 1, 1, "G", ins=["u"], outs=["y"])
    k = _rand(7, 2, 1, 1, "K", ins=["y"], outs=["u"])
    k = System(k.A, k.B, 0.2 * k.C, 0.1 * k.D, k.inputs, k.outputs, name="K")
    ours = feedback(g, k, sign=sign)
    ref = control.feedback(g.to_control(), k.to_control(), sign=sign)
    assert np.allclose(_resp(ours), _resp(ref), rtol=1e-9, atol=1e-9)


def test_append_matches_control():
    a, b = _rand(8, 2, 1, 1, "a"), _rand(9, 3, 2, 1, "b", ins=["p", "q"], outs=["r"])
    ours = append(a, b)
    ref = control.append(a.to_control(), b.to_control())
    assert np.allclose(_resp(ours), _resp(ref))
    assert ours.inputs == a.inputs + b.inputs


def test_upper_lft_with_parameters():
    # F_u(M, delta) = M22 + M21 delta (1 - M11 delta)^{-1} M12 at every frequency
    rng = np.random.default_rng(10)
    n = 3
    sysm = System(rng.standard_normal((n, n)) - 3 * np.eye(n), rng.standard_normal((n, 3)),
                  rng.standard_normal((3, n)), 0.1 * rng.standard_normal((3, 3)),
                  ["w", "u", "wd"], ["z", "y", "zd"])
    par = PlantParameter("k", 2.0, 0.5, ("wd",), ("zd",))
    plant = Plant(sysm, ("w",), ("u",), ("z",), ("y",), ("wd",), ("zd",), (par,))
    delta = 0.7
    closed = plant.with_parameters({"k": par.to_value(delta)})
    G = sysm.freqresp(W)
    for k, w in enumerate(W):
        M11, M12 = G[k][2:, 2:], G[k][2:, :2]
        M21, M22 = G[k][:2, 2:], G[k][:2, :2]
        ref = M22 + M21 * delta @ np.linalg.inv(np.eye(1) - M11 * delta) @ M12
        assert np.allclose(closed.system.freqresp([w])[0], ref, rtol=1e-10, atol=1e-10)
    with pytest.raises(ChannelError):
        plant.with_parameters({"k": 10.0})  # outside [nominal - scale, nominal + scale]


def test_ill_posed_loop_is_rejected():
    g = System(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[1.0]], ["u"], ["y"])
    k = static_gain([[1.0]], ["y"], ["u"])
    with pytest.raises(DimensionError, match="not well posed"):
        connect(g, k)


def test_validation_messages():
    with pytest.raises(DimensionError, match="square"):
        System([[1.0, 2.0]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(DimensionError, match="finite"):
        System([[np.nan]], [[1.0]], [[1.0]], [[0.0]])
    with pytest.raises(ChannelError, match="more than once"):
        System([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 0.0]], ["a", "a"])
    sysm = System(-np.eye(1), [[1.0, 1.0]], [[1.0], [1.0]], np.zeros((2, 2)), ["w", "u"],
                  ["z", "y"])
    with pytest.raises(ChannelError, match="no channel"):
        Plant(sysm, ("w",), (), ("z",), ("y",))


def test_plant_types_live_in_plants_only():
    # no back-compatibility shim: systems is the lower layer and does not know about plants
    import lmi_codesign.systems as systems

    with pytest.raises(AttributeError):
        systems.Plant  # noqa: B018


# Cross-check against python-control's named interconnection (control.interconnect), an
# independent implementation: it builds the closed loop from the signal names by its own route
# (a linearization of the interconnected system), so agreement of the *matrices* (same state
# order: the system's states, then the block's) is a check of our formulas and of our name
# matching. It refuses algebraic loops (a loop with feedthrough on both sides), so those cases
# are checked against control's exact LFT / feedback formulas instead. Tolerance: a few hundred
# roundings of the entries (matrices of order 1), far below any modelling effect.
_INTERCONNECT_RTOL = 1e-12


def _named(rng: np.random.Generator, n: int, ins: list[str], outs: list[str], name: str,
           feedthrough: bool) -> System:
    A = rng.standard_normal((n, n))
    A -= (np.max(np.linalg.eigvals(A).real) + 0.5) * np.eye(n)
    D = 0.3 * rng.standard_normal((len(outs), len(ins))) if feedthrough else np.zeros(
        (len(outs), len(ins)))
    return System(A, rng.standard_normal((n, len(ins))), rng.standard_normal((len(outs), n)), D,
                  ins, outs, [f"x{i}" for i in range(n)], name)


def _same_matrices(ours: System, ref, rtol: float = _INTERCONNECT_RTOL) -> None:
    ri = [list(ref.output_labels).index(o) for o in ours.outputs]
    ci = [list(ref.input_labels).index(i) for i in ours.inputs]
    theirs = (ref.A, np.asarray(ref.B)[:, ci], np.asarray(ref.C)[ri, :],
              np.asarray(ref.D)[np.ix_(ri, ci)])
    for x, y in zip((ours.A, ours.B, ours.C, ours.D), theirs):
        assert np.allclose(x, y, rtol=rtol, atol=rtol * max(1.0, float(np.abs(y).max(initial=0))))


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_connect_matches_control_interconnect(seed):
    rng = np.random.default_rng(seed)
    # signals deliberately out of order: the loop signals are matched by name, not position
    P = _named(rng, 5, ["u1", "w0", "u0", "w1"], ["y0", "z0", "y1"], "P", feedthrough=True)
    K = _named(rng, 2, ["y1", "y0"], ["u0", "u1"], "K", feedthrough=False)
    ours = connect(P, K)
    ref = control.interconnect([P.to_control(), K.to_control()], inplist=["w0", "w1"],
                               outlist=["z0"], inputs=["w0", "w1"], outputs=["z0"])
    assert ours.inputs == ("w0", "w1") and ours.outputs == ("z0",)
    assert ours.states == P.states + tuple(f"K.{s}" for s in K.states)
    _same_matrices(ours, ref)
    # a controller with feedthrough but a strictly proper loop (D_22 = 0): no algebraic loop
    D0 = np.array(P.D)
    D0[np.ix_(P.output_index(["y0", "y1"]), P.input_index(["u0", "u1"]))] = 0.0
    P0 = System(P.A, P.B, P.C, D0, P.inputs, P.outputs, P.states, "P")
    Kd = _named(rng, 2, ["y1", "y0"], ["u0", "u1"], "K", feedthrough=True)
    ref = control.interconnect([P0.to_control(), Kd.to_control()], inplist=["w0", "w1"],
                               outlist=["z0"], inputs=["w0", "w1"], outputs=["z0"])
    _same_matrices(connect(P0, Kd), ref)


@pytest.mark.parametrize("seed", [21, 22])
def test_algebraic_loop_matches_control_lft_and_feedback(seed):
    rng = np.random.default_rng(seed)
    P = _named(rng, 4, ["w0", "u0", "u1"], ["z0", "z1", "y0", "y1"], "P", feedthrough=True)
    K = _named(rng, 3, ["y0", "y1"], ["u0", "u1"], "K", feedthrough=True)
    # python-control's interconnect refuses the loop (I - D_K D_22 is regular: well posed) ...
    with pytest.raises(RuntimeError, match="algebraic loop"):
        control.interconnect([P.to_control(), K.to_control()], inplist=["w0"],
                             outlist=["z0", "z1"])
    # ... while its LFT (loop signals last, as in P) closes it with the exact formula
    ref = P.to_control().lft(K.to_control(), nu=2, ny=2)
    ref = control.ss(ref.A, ref.B, ref.C, ref.D, inputs=["w0"], outputs=["z0", "z1"])
    _same_matrices(connect(P, K), ref)
    S = _named(rng, 4, ["u0", "u1"], ["y0", "y1"], "S", feedthrough=True)
    for sign in (-1.0, 1.0):
        ref = control.feedback(S.to_control(), K.to_control(), sign=sign)
        ref = control.ss(ref.A, ref.B, ref.C, ref.D, inputs=list(S.inputs),
                         outputs=list(S.outputs))
        _same_matrices(feedback(S, K, sign=sign), ref)

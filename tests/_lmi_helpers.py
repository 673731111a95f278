"""Shared test data for the LMI path: COMPleib SOF problems and a synthetic flexible plant."""

from __future__ import annotations

import numpy as np

from lmi_codesign import compleib
from lmi_codesign.plants import Plant
from lmi_codesign.synthesis.lmi_path.affine_lft import AffineLftProblem
from lmi_codesign.synthesis.config import default_structure
from lmi_codesign.synthesis.nonsmooth.optimizer import stabilize
from lmi_codesign.synthesis.problem import TuningProblem


def sof_problem(name: str) -> TuningProblem:
    """Static output feedback on the COMPleib problem ``name`` (the problems' usual setting)."""
    p = compleib.load(name)
    return TuningProblem(p, default_structure(p, 0))


def stabilized(problem: TuningProblem) -> np.ndarray:
    """A stabilizing start from the structure's initial values (spectral-abscissa phase)."""
    th, alpha, _ = stabilize(problem, problem.structure.initial())
    assert alpha < 0, f"{problem.name}: no stabilizing start (alpha = {alpha})"
    return th


def flex_plant(n_modes: int, seed: int = 0, nu: int = 2, ny: int = 2, nw: int = 2) -> Plant:
    """A lightly damped modal plant (damping 0.5-3 %, modes 0.5-50 rad/s), stable open loop."""
    rng = np.random.default_rng(seed)
    om = np.geomspace(0.5, 50.0, n_modes)
    ze = rng.uniform(0.005, 0.03, n_modes)
    n = 2 * n_modes
    A = np.zeros((n, n))
    for i, (w, z) in enumerate(zip(om, ze)):
        A[2 * i:2 * i + 2, 2 * i:2 * i + 2] = [[0.0, w], [-w, -2.0 * z * w]]
    Bu, Bw = np.zeros((n, nu)), np.zeros((n, nw))
    Cy, Cz = np.zeros((ny, n)), np.zeros((ny, n))
    for i in range(n_modes):
        Bu[2 * i + 1] = rng.standard_normal(nu) / np.sqrt(n_modes)
        Bw[2 * i + 1] = rng.standard_normal(nw) / np.sqrt(n_modes)
        phi = rng.standard_normal(ny)
        Cy[:, 2 * i], Cy[:, 2 * i + 1] = phi, 0.1 * phi
        Cz[:, 2 * i] = rng.standard_normal(ny)
    C1 = np.vstack([Cz, np.zeros((nu, n))])
    D12 = np.vstack([np.zeros((ny, nu)), 0.1 * np.eye(nu)])
    D21 = 0.05 * np.eye(ny, nw)
    return Plant.from_matrices(A, Bw, Bu, C1, Cy, None, D12, D21, None, name=f"flex{n}")


def flex_affine(n_modes: int, n_K: int = 2, seed: int = 0) -> AffineLftProblem:
    """The flexible plant with a full order-``n_K`` controller, ``A_K = -I + theta`` (stable at 0)."""
    p = flex_plant(n_modes, seed)
    nu, ny = len(p.u), len(p.y)
    M0 = np.zeros((n_K + nu, n_K + ny))
    M0[:n_K, :n_K] = -np.eye(n_K)
    m = (n_K + nu) * (n_K + ny)
    Ms = np.zeros((m, n_K + nu, n_K + ny))
    for i in range(m):
        Ms[i].flat[i] = 1.0
    return AffineLftProblem.from_plants([p], M0, Ms, n_K=n_K, u=p.u, y=p.y)


def channel_plant(A, B1, B2, C1, C2, D11=None, D12=None, D21=None, name="p") -> Plant:
    """A ``w -> z`` channel plant from its blocks (``D22 = 0``)."""
    return Plant.from_matrices(A, B1, B2, C1, C2, D11, D12, D21, None, name=name)


def regular_random_plant() -> Plant:
    """A regular 4-state plant (``D12``, ``D21`` of full rank), seed 3, for the full-order
    bounds (``tests/test_fullorder.py`` tunes an order-2 controller on it: 0.4333659)."""
    rng = np.random.default_rng(3)
    n = 4
    A = rng.standard_normal((n, n)) - 3.0 * np.eye(n)
    B1, B2 = rng.standard_normal((n, 2)), rng.standard_normal((n, 1))
    C1 = np.vstack([rng.standard_normal((1, n)), np.zeros((1, n))])
    C2 = rng.standard_normal((1, n))
    return channel_plant(A, B1, B2, C1, C2, np.zeros((2, 2)), np.array([[0.0], [1.0]]),
                         np.array([[0.0, 1.0]]))


def first_order_plant(a: float) -> Plant:
    """``x' = a x + w1 + u``, ``z = [x; u]``, ``y = x + w2``: a first-order regular plant."""
    return Plant.from_matrices(np.array([[a]]), np.array([[1.0, 0.0]]), np.array([[1.0]]),
                               np.array([[1.0], [0.0]]), np.array([[1.0]]), np.zeros((2, 2)),
                               np.array([[0.0], [1.0]]), np.array([[0.0, 1.0]]), None,
                               name=f"first-order a={a}")

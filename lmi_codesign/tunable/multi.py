"""Single-input multi-output blocks that share their dynamics.

A bank of ``N`` PI laws reading the *same* signal, ``v_i = kp_i y + ki_i / s y``, realized as
``N`` separate PI blocks has ``N`` integrators fed by the same input: ``N - 1`` combinations of
them (``x_i - x_j``) are uncontrollable and sit at ``s = 0`` for every gain value, so such a
closed loop is never internally stable. The minimal realization has one integrator:

.. math::  x' = y, \\qquad v = k_i\\, x + k_p\\, y, \\qquad k_p, k_i \\in \\mathbb R^N,

which :class:`SharedPI` implements (the ELMO strategy IV law ``v_i = PI_i(s) y`` of Perez et
al. 2016 is of this kind).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .base import AffineBlock, ParameterSpec, resolve_bounds, signal_tuple

__all__ = ["SharedPI"]


@dataclass(frozen=True, eq=False, repr=False)
class SharedPI(AffineBlock):
    """``N`` PI laws on one input with one shared integrator (affine in its ``2 N`` gains).

    Parameters
    ----------
    name : str
    inputs : str or 1-sequence of str
        The one signal read.
    outputs : sequence of str
        The ``N`` signals driven.
    bounds, initial_values, scale
        Per-parameter settings; parameter names ``"kp[i]"`` and ``"ki[i]"``.
    """

    name: str
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    bounds: object = None
    initial_values: Mapping[str, float] | None = None
    scale: object = None
    n_states: int = field(default=1, init=False)
    parameters: tuple[ParameterSpec, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "inputs", signal_tuple(self.name, "input", self.inputs))
        object.__setattr__(self, "outputs", signal_tuple(self.name, "output", self.outputs))
        if len(self.inputs) != 1:
            from ..errors import StructureError

            raise StructureError(f"block {self.name!r}: a shared PI reads exactly one signal, "
                                 f"found {list(self.inputs)}")
        local = self._local_names()
        object.__setattr__(self, "parameters",
                           resolve_bounds(self.name, local, self.bounds,
                                          dict(self.initial_values or {}) or None, self.scale))

    def _local_names(self) -> list[str]:
        n = len(self.outputs)
        return [f"kp[{i}]" for i in range(n)] + [f"ki[{i}]" for i in range(n)]

    def _affine_data(self) -> tuple[np.ndarray, np.ndarray]:
        n = len(self.outputs)
        # M = [[A, B], [C, D]] with A = 0 (1x1), B = 1, C = ki (n x 1), D = kp (n x 1)
        M0 = np.zeros((1 + n, 2))
        M0[0, 1] = 1.0
        Ms = np.zeros((2 * n,) + M0.shape)
        for i in range(n):
            Ms[i, 1 + i, 1] = 1.0       # kp[i] -> D[i, 0]
            Ms[n + i, 1 + i, 0] = 1.0   # ki[i] -> C[i, 0]
        return M0, Ms

    def gains(self, theta: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
        """``(kp, ki)`` vectors of a parameter vector of this block."""
        t = np.asarray(theta, dtype=float)
        n = len(self.outputs)
        return t[:n].copy(), t[n:].copy()

"""Stacking tunable blocks into one augmented controller ``diag(C(s), delta I)``.

Blocks may share signals: two blocks reading the same measurement both see it, and two blocks
driving the same control add their outputs (strategy II of the ELMO paper: ``M_G = PID(s) theta
+ PD(s) y``). The augmented controller reads the union of the blocks' inputs and drives the
union of their outputs (in order of first appearance). Its realization matrix is

.. math::

    M(\\theta) = \\sum_b L_b\\, M_b(\\theta_b)\\, R_b,

where ``L_b`` places block ``b``'s state rows and output rows, and ``R_b`` its state columns and
input columns; it is affine in ``theta`` when every block is.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Mapping, Sequence

import numpy as np

from ..errors import StructureError
from ..systems import System
from .base import ParameterSpec, TunableBlock
from .blocks import PlantParameterBlock

__all__ = ["ControllerStructure", "Assembly"]


@dataclass(frozen=True, eq=False)
class Assembly:
    """Index maps that assemble the realization matrix of a subset of blocks.

    ``rows[b]``/``cols[b]`` are the rows/columns of block ``b``'s matrix inside the assembled
    ``M`` of shape ``(k + n_u, k + n_y)``, where ``k`` is the number of states of the subset and
    ``n_u``/``n_y`` the structure's full output/input counts. ``blocks`` are indices into
    :attr:`ControllerStructure.blocks`.
    """

    blocks: tuple[int, ...]
    n_states: int
    shape: tuple[int, int]
    rows: tuple[np.ndarray, ...]
    cols: tuple[np.ndarray, ...]

    def matrix(self, block_matrices: Sequence[np.ndarray]) -> np.ndarray:
        """Assemble ``M`` from the matrices of *all* blocks (only the subset is used)."""
        M = np.zeros(self.shape)
        for b, ix in zip(self.blocks, self._index()):
            M[ix] += block_matrices[b]
        return M

    def _index(self) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
        """``np.ix_(rows[b], cols[b])`` of every block, built once (the optimizer assembles
        and differentiates thousands of times per run)."""
        ix = self.__dict__.get("_ix")
        if ix is None:
            ix = tuple(np.ix_(r, c) for r, c in zip(self.rows, self.cols))
            object.__setattr__(self, "_ix", ix)
        return ix

    def gradient(self, G: np.ndarray, block_jacobians: Sequence[np.ndarray],
                 slices: Sequence[slice], n_parameters: int) -> np.ndarray:
        """Chain rule: from ``d f / d M`` (shape of ``M``) to ``d f / d theta``."""
        g = np.zeros(n_parameters)
        for b, ix in zip(self.blocks, self._index()):
            J = block_jacobians[b]
            if J.shape[0]:
                # np.tensordot(J, G[ix], axes=([1, 2], [0, 1])) without its wrapping: the same
                # reshapes and np.dot
                g[slices[b]] = np.dot(J.reshape(J.shape[0], -1), G[ix].reshape(-1))
        return g


@dataclass(frozen=True, eq=False)
class ControllerStructure:
    """An augmented structured controller built from tunable blocks.

    Parameters
    ----------
    blocks : sequence of TunableBlock
        Block names must be unique (parameter names ``"<block>.<param>"`` are then unique).

    Attributes
    ----------
    inputs, outputs : tuple of str
        Signals read / driven by the augmented controller.
    parameters : tuple of ParameterSpec
        All parameters, block by block.
    """

    blocks: tuple[TunableBlock, ...]
    inputs: tuple[str, ...] = field(default=(), init=False)
    outputs: tuple[str, ...] = field(default=(), init=False)
    parameters: tuple[ParameterSpec, ...] = field(default=(), init=False)

    def __post_init__(self) -> None:
        blocks = tuple(self.blocks)
        if not blocks:
            raise StructureError("controller structure: expected at least one block, found none")
        for b in blocks:
            if not isinstance(b, TunableBlock):
                raise StructureError(f"controller structure: expected tunable blocks, found "
                                     f"{type(b).__name__}")
        names = [b.name for b in blocks]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise StructureError(f"controller structure: block names {dup} are used more than "
                                 "once; every block needs its own name")
        ins: list[str] = []
        outs: list[str] = []
        for b in blocks:
            ins += [s for s in b.inputs if s not in ins]
            outs += [s for s in b.outputs if s not in outs]
        clash = sorted(set(ins) & set(outs))
        if clash:
            raise StructureError(f"controller structure: signals {clash} are both read and "
                                 "driven by the controller")
        object.__setattr__(self, "blocks", blocks)
        object.__setattr__(self, "inputs", tuple(ins))
        object.__setattr__(self, "outputs", tuple(outs))
        object.__setattr__(self, "parameters", tuple(p for b in blocks for p in b.parameters))
        slices, start = [], 0
        for b in blocks:
            slices.append(slice(start, start + b.n_parameters))
            start += b.n_parameters
        object.__setattr__(self, "_slices", tuple(slices))
        object.__setattr__(self, "_full", self.assembly(range(len(blocks))))

    # ------------------------------------------------------------------ parameters
    @property
    def parameter_names(self) -> tuple[str, ...]:
        """All parameter names ``"<block>.<param>"`` in vector order."""
        return tuple(p.name for p in self.parameters)

    @property
    def n_parameters(self) -> int:
        return len(self.parameters)

    @property
    def n_states(self) -> int:
        """Total number of controller states."""
        return sum(b.n_states for b in self.blocks)

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds (``-inf`` where none)."""
        return np.array([p.lower for p in self.parameters], dtype=float)

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds (``inf`` where none)."""
        return np.array([p.upper for p in self.parameters], dtype=float)

    @property
    def bounds(self) -> list[tuple[float, float]]:
        """``[(lower, upper), ...]`` per parameter."""
        return [(p.lower, p.upper) for p in self.parameters]

    @property
    def slices(self) -> tuple[slice, ...]:
        """The slice of the parameter vector owned by each block."""
        return self._slices

    def initial(self) -> np.ndarray:
        """The deterministic start (every parameter's initial value)."""
        return np.array([p.initial for p in self.parameters], dtype=float)

    def random_start(self, rng: np.random.Generator) -> np.ndarray:
        """A random start (see :meth:`ParameterSpec.random`)."""
        return np.array([p.random(rng) for p in self.parameters], dtype=float)

    def values(self, theta: Sequence[float]) -> dict[str, float]:
        """``{name: value}`` for a parameter vector."""
        t = self.check_theta(theta)
        return {n: float(v) for n, v in zip(self.parameter_names, t)}

    def theta(self, values: Mapping[str, float] | None = None) -> np.ndarray:
        """A parameter vector from ``{name: value}`` (missing names take their initial value).

        Raises
        ------
        StructureError
            For an unknown name.
        """
        t = self.initial()
        index = {n: i for i, n in enumerate(self.parameter_names)}
        for k, v in (values or {}).items():
            if k not in index:
                raise StructureError(f"controller structure: no parameter named {k!r}; "
                                     f"available: {list(self.parameter_names)}")
            t[index[k]] = float(v)
        return t

    def check_theta(self, theta: Sequence[float]) -> np.ndarray:
        t = np.asarray(theta, dtype=float).reshape(-1)
        if t.size != self.n_parameters:
            raise StructureError(f"controller structure: expected {self.n_parameters} parameter "
                                 f"values, found {t.size}")
        return t

    def clip(self, theta: Sequence[float]) -> np.ndarray:
        """Project onto the bounds."""
        return np.clip(self.check_theta(theta), self.lower, self.upper)

    def block(self, name: str) -> TunableBlock:
        """The block called ``name``."""
        for b in self.blocks:
            if b.name == name:
                return b
        raise StructureError(f"controller structure: no block named {name!r}; blocks: "
                             f"{[b.name for b in self.blocks]}")

    @property
    def parameter_blocks(self) -> tuple[PlantParameterBlock, ...]:
        """The plant-parameter blocks (``delta`` closing LFR channels)."""
        return tuple(b for b in self.blocks if isinstance(b, PlantParameterBlock))

    # ------------------------------------------------------------------ realization
    def assembly(self, blocks: Iterable[int]) -> Assembly:
        """Index maps for the sub-controller made of the given blocks (by index)."""
        idx = tuple(sorted(set(int(b) for b in blocks)))
        k = sum(self.blocks[b].n_states for b in idx)
        iin = {s: i for i, s in enumerate(self.inputs)}
        iout = {s: i for i, s in enumerate(self.outputs)}
        rows, cols, off = [], [], 0
        for b in idx:
            blk = self.blocks[b]
            st = np.arange(off, off + blk.n_states)
            rows.append(np.concatenate([st, k + np.array([iout[s] for s in blk.outputs],
                                                         dtype=int)]).astype(int))
            cols.append(np.concatenate([st, k + np.array([iin[s] for s in blk.inputs],
                                                         dtype=int)]).astype(int))
            off += blk.n_states
        return Assembly(idx, k, (k + len(self.outputs), k + len(self.inputs)), tuple(rows),
                        tuple(cols))

    def block_matrices(self, theta: Sequence[float]) -> list[np.ndarray]:
        t = self.check_theta(theta)
        return [b.matrix(t[s]) for b, s in zip(self.blocks, self._slices)]

    def block_jacobians(self, theta: Sequence[float]) -> list[np.ndarray]:
        t = self.check_theta(theta)
        return [b.jacobian(t[s]) for b, s in zip(self.blocks, self._slices)]

    def matrix(self, theta: Sequence[float]) -> np.ndarray:
        """The augmented realization matrix ``[[A_K, B_K], [C_K, D_K]]``."""
        return self._full.matrix(self.block_matrices(theta))

    def jacobian(self, theta: Sequence[float]) -> np.ndarray:
        """``dM/dtheta_i`` for every parameter, shape ``(p, k + n_u, k + n_y)``."""
        mats = self.block_jacobians(theta)
        J = np.zeros((self.n_parameters,) + self._full.shape)
        for b, r, c in zip(self._full.blocks, self._full.rows, self._full.cols):
            s = self._slices[b]
            for i in range(s.stop - s.start):
                J[s.start + i][np.ix_(r, c)] += mats[b][i]
        return J

    def affine(self) -> tuple[np.ndarray, np.ndarray] | None:
        """``(M0, Ms)`` with ``M(theta) = M0 + sum_i theta_i Ms[i]``, or None when a block is not
        affine (a tunable derivative-filter time constant)."""
        parts = [b.affine() for b in self.blocks]
        if any(p is None for p in parts):
            return None
        M0 = self._full.matrix([p[0] for p in parts])
        Ms = np.zeros((self.n_parameters,) + self._full.shape)
        for b, r, c in zip(self._full.blocks, self._full.rows, self._full.cols):
            s = self._slices[b]
            for i in range(s.stop - s.start):
                Ms[s.start + i][np.ix_(r, c)] += parts[b][1][i]
        return M0, Ms

    def controller(self, theta: Sequence[float], name: str = "K") -> System:
        """The augmented controller (every block, plant-parameter blocks included)."""
        return self._system(self._full, self.block_matrices(theta), name)

    def control_part(self, theta: Sequence[float], name: str = "K") -> System:
        """The controller ``C(s)`` alone: the blocks that are not plant parameters.

        Its inputs/outputs are those of the controller blocks only.
        """
        keep = [i for i, b in enumerate(self.blocks) if not isinstance(b, PlantParameterBlock)]
        if not keep:
            return System(np.zeros((0, 0)), np.zeros((0, 0)), np.zeros((0, 0)),
                          np.zeros((0, 0)), (), (), (), name)
        sub = self.assembly(keep)
        mats = self.block_matrices(theta)
        full = self._system(sub, mats, name)
        ins = [s for s in self.inputs if any(s in self.blocks[i].inputs for i in keep)]
        outs = [s for s in self.outputs if any(s in self.blocks[i].outputs for i in keep)]
        return full.subsystem(ins, outs)

    def _system(self, asm: Assembly, mats: Sequence[np.ndarray], name: str) -> System:
        M = asm.matrix(mats)
        k = asm.n_states
        states = [f"{self.blocks[b].name}.x[{i}]" for b in asm.blocks
                  for i in range(self.blocks[b].n_states)]
        return System(M[:k, :k], M[:k, k:], M[k:, :k], M[k:, k:], self.inputs, self.outputs,
                      states, name)

    def describe(self) -> str:
        lines = [f"controller structure: {len(self.blocks)} blocks, {self.n_parameters} "
                 f"parameters, {self.n_states} states"]
        lines += ["  " + b.describe() for b in self.blocks]
        return "\n".join(lines)

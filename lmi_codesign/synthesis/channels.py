"""Channel models: the design plant seen by the structure, and each channel's augmented plant.

See :mod:`lmi_codesign.synthesis.problem` for the closed-loop algebra (the controller states
absorbed into the plant so that the controller is the static realization matrix ``M``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np

from ..errors import ChannelError, StructureError
from ..plants import Plant
from ..requirements import Channel
from ..systems import System, connect
from ..tunable.structure import Assembly, ControllerStructure

__all__ = ["design_plant", "ChannelModel"]


# ====================================================================== design plant
def design_plant(plant: Plant, structure: ControllerStructure,
                 fixed_parameters: Mapping[str, float] | None = None) -> Plant:
    """The plant as the structure sees it.

    Tuned plant parameters (those of the structure's
    :class:`~lmi_codesign.tunable.PlantParameterBlock`) move their ``w_delta``/``z_delta``
    channels into ``u``/``y``; the other parameters are closed at ``fixed_parameters``
    (physical values; nominal by default). Controls the structure does not drive and
    measurements it does not read are dropped. ``u`` = structure outputs, ``y`` = structure
    inputs, in the structure's order.

    Raises
    ------
    StructureError
        If a block reads or drives signals the plant does not have, or tunes a parameter the
        plant does not have.
    """
    fixed = dict(fixed_parameters or {})
    tuned = {}
    for b in structure.parameter_blocks:
        p = b.parameter
        try:
            plant_p = plant.parameter(p.name)
        except ChannelError as exc:
            raise StructureError(f"block {b.name!r}: tunes parameter {p.name!r}, which the plant "
                                 f"{plant.name!r} does not have ({exc})") from exc
        if tuple(plant_p.inputs) != tuple(p.inputs) or tuple(plant_p.outputs) != tuple(p.outputs):
            raise StructureError(f"block {b.name!r}: parameter {p.name!r} channels "
                                 f"{p.outputs}->{p.inputs} differ from the plant's "
                                 f"{plant_p.outputs}->{plant_p.inputs}")
        if p.name in fixed:
            raise StructureError(f"parameter {p.name!r} is both tuned (block {b.name!r}) and "
                                 "fixed")
        tuned[p.name] = plant_p
    sys = plant.system
    for p in plant.parameters:
        if p.name not in tuned:
            v = fixed.pop(p.name, None)
            sys = connect(sys, p.block(0.0 if v is None else p.to_delta(v)))
    if fixed:
        raise StructureError(f"fixed parameters {sorted(fixed)} are not parameters of plant "
                             f"{plant.name!r} ({[p.name for p in plant.parameters]})")
    u_ok = set(plant.u) | {n for p in tuned.values() for n in p.inputs}
    y_ok = set(plant.y) | {n for p in tuned.values() for n in p.outputs}
    for b in structure.blocks:
        bad_in = [s for s in b.inputs if s not in y_ok]
        bad_out = [s for s in b.outputs if s not in u_ok]
        if bad_in or bad_out:
            raise StructureError(
                f"block {b.name!r}: signals missing from plant {plant.name!r}: inputs "
                f"{bad_in} are not measurements (y = {list(plant.y)}), outputs {bad_out} are "
                f"not controls (u = {list(plant.u)})"
                + (f"; tuned parameter channels: {sorted(u_ok - set(plant.u))} / "
                   f"{sorted(y_ok - set(plant.y))}" if tuned else ""))
    ins = list(plant.w) + list(structure.outputs)
    outs = list(plant.z) + list(structure.inputs)
    sub = sys.subsystem(ins, outs, name=plant.name)
    meta = dict(plant.metadata)
    meta["tuned_parameters"] = sorted(tuned)
    return Plant(sub, plant.w, structure.outputs, plant.z, structure.inputs, metadata=meta)


# ====================================================================== channel models
@dataclass(frozen=True, eq=False)
class ChannelModel:
    """A channel with the augmented plant that absorbs the involved blocks' states.

    Attributes
    ----------
    name, requirement : str
    plant : Plant
        The channel plant ``P_j``.
    assembly : Assembly
        Which blocks take part, and where their matrices go in ``M_j``.
    A, B1, B2, C1, C2, D11, D12, D21, D22 : ndarray
        The augmented plant (tilde matrices of the module docstring) for ``M_j``.
    """

    name: str
    requirement: str
    plant: Plant
    assembly: Assembly
    A: np.ndarray
    B1: np.ndarray
    B2: np.ndarray
    C1: np.ndarray
    C2: np.ndarray
    D11: np.ndarray
    D12: np.ndarray
    D21: np.ndarray
    D22: np.ndarray

    @property
    def has_d22(self) -> bool:
        return bool(np.any(self.D22))

    @classmethod
    def build(cls, channel: Channel, structure: ControllerStructure) -> "ChannelModel":
        p = channel.plant
        s = p.system
        if tuple(p.u) != structure.outputs or tuple(p.y) != structure.inputs:
            raise StructureError(f"channel {channel.name!r}: its plant's u/y {list(p.u)} / "
                                 f"{list(p.y)} differ from the structure's outputs/inputs "
                                 f"{list(structure.outputs)} / {list(structure.inputs)}")
        A, B1, B2, C1, C2 = p.A, p.B1, p.B2, p.C1, p.C2
        D11, D12, D21, D22 = p.D11, p.D12, p.D21, p.D22
        reads = np.any(np.hstack([C2, D21, D22]) != 0, axis=1)    # y signals that move
        writes = np.any(np.vstack([B2, D12, D22]) != 0, axis=0)   # u signals that matter
        yi = {n: i for i, n in enumerate(p.y)}
        ui = {n: i for i, n in enumerate(p.u)}
        involved = [b for b, blk in enumerate(structure.blocks)
                    if any(reads[yi[n]] for n in blk.inputs)
                    and any(writes[ui[n]] for n in blk.outputs)]
        asm = structure.assembly(involved)
        n, k = s.n_states, asm.n_states
        nu, ny = len(p.u), len(p.y)
        nw, nz = len(p.w), len(p.z)
        At = np.zeros((n + k, n + k))
        At[:n, :n] = A
        B1t = np.vstack([B1, np.zeros((k, nw))])
        B2t = np.zeros((n + k, k + nu))
        B2t[:n, k:] = B2
        B2t[n:, :k] = np.eye(k)
        C1t = np.hstack([C1, np.zeros((nz, k))])
        C2t = np.zeros((k + ny, n + k))
        C2t[:k, n:] = np.eye(k)
        C2t[k:, :n] = C2
        D12t = np.hstack([np.zeros((nz, k)), D12])
        D21t = np.vstack([np.zeros((k, nw)), D21])
        D22t = np.zeros((k + ny, k + nu))
        D22t[k:, k:] = D22
        return cls(channel.name, channel.requirement, p, asm, At, B1t, B2t, C1t, C2t, D11,
                   D12t, D21t, D22t)

    def closed(self, M: np.ndarray) -> "_Closed":
        """Closed-loop data at the realization matrix ``M`` (module docstring)."""
        if self.has_d22:
            L = np.linalg.inv(np.eye(M.shape[0]) - M @ self.D22)
            R = np.linalg.inv(np.eye(self.D22.shape[0]) - self.D22 @ M)
            LM = L @ M
        else:
            L = R = None
            LM = M
        B2L = self.B2 if L is None else self.B2 @ L
        D12L = self.D12 if L is None else self.D12 @ L
        Cy = self.C2 if R is None else R @ self.C2
        Dyw = self.D21 if R is None else R @ self.D21
        B2LM = self.B2 @ LM
        D12LM = self.D12 @ LM
        return _Closed(self.A + B2LM @ self.C2, self.B1 + B2LM @ self.D21,
                       self.C1 + D12LM @ self.C2, self.D11 + D12LM @ self.D21, B2L, D12L, Cy,
                       Dyw)

    def affine(self, structure: ControllerStructure) -> tuple[np.ndarray, np.ndarray] | None:
        """``(M0_j, Ms_j)`` of this channel's sub-controller (same layout as ``M_j``), or None."""
        parts = [structure.blocks[b].affine() for b in self.assembly.blocks]
        if any(p is None for p in parts):
            return None
        asm = self.assembly
        full = [np.zeros(blk.shape) for blk in structure.blocks]
        for b, part in zip(asm.blocks, parts):
            full[b] = part[0]
        M0 = asm.matrix(full)
        Ms = np.zeros((structure.n_parameters,) + asm.shape)
        for b, r, c in zip(asm.blocks, asm.rows, asm.cols):
            s = structure.slices[b]
            for i in range(s.stop - s.start):
                Ms[s.start + i][np.ix_(r, c)] += structure.blocks[b].affine()[1][i]
        return M0, Ms


@dataclass(frozen=True, eq=False)
class _Closed:
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Br: np.ndarray     # from an input added at the controller output
    Dzr: np.ndarray
    Cy: np.ndarray     # to the controller input
    Dyw: np.ndarray

    def system(self, ch: ChannelModel) -> System:
        return System(self.A, self.B, self.C, self.D, ch.plant.w, ch.plant.z, None, ch.name)

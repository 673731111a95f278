"""Plants in standard (LFR) form: a system with its channel groups, and plant parameters.

* :class:`Plant` -- a :class:`~lmi_codesign.systems.System` plus the partition of its inputs
  into disturbances ``w``, controls ``u`` and parameter channels ``w_delta``, and of its outputs
  into performances ``z``, measurements ``y`` and parameter channels ``z_delta`` (the partition
  idea follows RobustAndOptimalControl.jl's ``ExtendedStateSpace``);
* :class:`PlantParameter` -- a real plant parameter such as the payload mass,
  ``value = nominal + scale * delta`` with ``delta in [-1, 1]``, closed as
  ``w_delta = delta * z_delta`` on its channels (an upper LFT,
  :meth:`Plant.with_parameters`).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping, Sequence

import numpy as np

from .errors import ChannelError, DimensionError
from .systems import System, _as_real_matrix, _check_names, connect, static_gain
from .tolerances import BOUND_RTOL

__all__ = ["Plant", "PlantParameter", "GROUPS_IN", "GROUPS_OUT"]

#: Input channel groups of a plant, in the order of the standard form.
GROUPS_IN = ("w", "u", "w_delta")
#: Output channel groups of a plant, in the order of the standard form.
GROUPS_OUT = ("z", "y", "z_delta")


@dataclass(frozen=True)
class PlantParameter:
    """A real plant parameter in LFR form: ``value = nominal + scale * delta``, ``|delta| <= 1``.

    Closing the parameter means ``w_delta = delta * z_delta`` on the listed channels (``delta``
    repeated once per channel pair).

    Parameters
    ----------
    name : str
        Parameter name (for example ``"payload_mass"``).
    nominal, scale : float
        Physical value at ``delta = 0`` and half-range (``scale > 0``).
    inputs, outputs : tuple of str
        The plant's ``w_delta`` inputs and ``z_delta`` outputs for this parameter (same count).
    unit : str
        Physical unit, for reports.
    """

    name: str
    nominal: float
    scale: float
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    unit: str = ""

    def __post_init__(self) -> None:
        if not (np.isfinite(self.nominal) and np.isfinite(self.scale) and self.scale > 0):
            raise ChannelError(f"parameter {self.name!r}: expected a finite nominal and a "
                               f"positive scale, found nominal={self.nominal}, scale={self.scale}")
        object.__setattr__(self, "inputs", tuple(self.inputs))
        object.__setattr__(self, "outputs", tuple(self.outputs))
        if len(self.inputs) != len(self.outputs) or not self.inputs:
            raise ChannelError(f"parameter {self.name!r}: expected as many w_delta inputs as "
                               f"z_delta outputs (at least one), found {len(self.inputs)} and "
                               f"{len(self.outputs)}")

    @property
    def low(self) -> float:
        """Physical value at ``delta = -1``."""
        return self.nominal - self.scale

    @property
    def high(self) -> float:
        """Physical value at ``delta = +1``."""
        return self.nominal + self.scale

    def to_delta(self, value: float) -> float:
        """Normalized ``delta`` of a physical value (raises if outside ``[low, high]``)."""
        d = (float(value) - self.nominal) / self.scale
        if not -1.0 - BOUND_RTOL <= d <= 1.0 + BOUND_RTOL:
            raise ChannelError(f"parameter {self.name!r}: value {value} {self.unit} is outside "
                               f"its declared range [{self.low}, {self.high}] {self.unit}")
        return float(np.clip(d, -1.0, 1.0))

    def to_value(self, delta: float) -> float:
        """Physical value of a normalized ``delta``."""
        return self.nominal + self.scale * float(delta)

    def block(self, delta: float) -> System:
        """The static block ``w_delta = delta * z_delta`` for these channels."""
        k = len(self.inputs)
        return static_gain(delta * np.eye(k), self.outputs, self.inputs, f"delta_{self.name}")


@dataclass(frozen=True, eq=False)
class Plant:
    """A plant in standard (LFR) form: a :class:`System` with its channels grouped.

    Inputs are partitioned into ``w`` (disturbances), ``u`` (controls) and ``w_delta`` (parameter
    channels); outputs into ``z`` (performance), ``y`` (measurements) and ``z_delta``. Every
    signal belongs to exactly one group. ``parameters`` describe how the ``delta`` channels close.

    The standard-form blocks ``A, B1, B2, C1, C2, D11, D12, D21, D22`` of the HIFOO plant
    structure are available as properties (parameter channels excluded).
    """

    system: System
    w: tuple[str, ...]
    u: tuple[str, ...]
    z: tuple[str, ...]
    y: tuple[str, ...]
    w_delta: tuple[str, ...] = ()
    z_delta: tuple[str, ...] = ()
    parameters: tuple[PlantParameter, ...] = ()
    metadata: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        for g in ("w", "u", "z", "y", "w_delta", "z_delta"):
            object.__setattr__(self, g, tuple(getattr(self, g)))
        object.__setattr__(self, "parameters", tuple(self.parameters))
        s = self.system
        for kind, groups, names in (("input", GROUPS_IN, s.inputs),
                                    ("output", GROUPS_OUT, s.outputs)):
            listed: dict[str, str] = {}
            for g in groups:
                for n in getattr(self, g):
                    if n in listed:
                        raise ChannelError(f"plant {s.name!r}: {kind} {n!r} is listed in both "
                                           f"groups {listed[n]!r} and {g!r}")
                    if n not in names:
                        raise ChannelError(f"plant {s.name!r}: group {g!r} lists {kind} {n!r}, "
                                           f"which the system does not have; available: "
                                           f"{list(names)}")
                    listed[n] = g
            missing = [n for n in names if n not in listed]
            if missing:
                raise ChannelError(f"plant {s.name!r}: {kind}s {missing} belong to no channel "
                                   f"group; every {kind} must be in one of {list(groups)}")
        if not self.w:
            raise ChannelError(f"plant {s.name!r}: expected at least one disturbance input (w), "
                               "found none")
        if not self.z:
            raise ChannelError(f"plant {s.name!r}: expected at least one performance output (z), "
                               "found none")
        pin = [n for p in self.parameters for n in p.inputs]
        pout = [n for p in self.parameters for n in p.outputs]
        if sorted(pin) != sorted(self.w_delta) or sorted(pout) != sorted(self.z_delta):
            raise ChannelError(f"plant {s.name!r}: parameter channels {pin} -> {pout} do not match "
                               f"the groups w_delta={list(self.w_delta)}, "
                               f"z_delta={list(self.z_delta)}")

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_matrices(cls, A, B1, B2, C1, C2, D11=None, D12=None, D21=None, D22=None, *,
                      w: Sequence[str] | None = None, u: Sequence[str] | None = None,
                      z: Sequence[str] | None = None, y: Sequence[str] | None = None,
                      states: Sequence[str] | None = None, name: str = "",
                      metadata: Mapping[str, object] | None = None) -> "Plant":
        """Build a plant from the standard-form blocks (missing D blocks are zero).

        Shapes are checked block by block; the error names the block (``B1``, ``D21``, ...).
        """
        label = f"plant {name!r}" if name else "plant"
        A = np.asarray(A, dtype=float)
        if A.ndim != 2 or A.shape[0] != A.shape[1]:
            raise DimensionError(f"{label}: A must be a square matrix, found shape {A.shape}")
        n = A.shape[0]
        B1 = _as_real_matrix(B1, f"{label}: B1", (n, None))
        B2 = _as_real_matrix(B2, f"{label}: B2", (n, None))
        C1 = _as_real_matrix(C1, f"{label}: C1", (None, n))
        C2 = _as_real_matrix(C2, f"{label}: C2", (None, n))
        nw, nu, nz, ny = B1.shape[1], B2.shape[1], C1.shape[0], C2.shape[0]

        def blk(val, lab, r, c):
            if val is None or (np.size(val) == 0 and r * c == 0):
                return np.zeros((r, c))
            return _as_real_matrix(val, f"{label}: {lab}", (r, c))

        D11 = blk(D11, "D11", nz, nw)
        D12 = blk(D12, "D12", nz, nu)
        D21 = blk(D21, "D21", ny, nw)
        D22 = blk(D22, "D22", ny, nu)
        w = _check_names(w, nw, "w", f"{label}: w")
        u = _check_names(u, nu, "u", f"{label}: u")
        z = _check_names(z, nz, "z", f"{label}: z")
        y = _check_names(y, ny, "y", f"{label}: y")
        system = System(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                        np.block([[D11, D12], [D21, D22]]), w + u, z + y, states, name)
        return cls(system, w, u, z, y, metadata=dict(metadata or {}))

    # ------------------------------------------------------------------ blocks
    @property
    def name(self) -> str:
        return self.system.name

    @property
    def n_states(self) -> int:
        return self.system.n_states

    def block(self, outputs: str | Sequence[str], inputs: str | Sequence[str]) -> np.ndarray:
        """The D-matrix block between output group(s) and input group(s)."""
        oo = self.system.output_index(self._group_names(outputs))
        ii = self.system.input_index(self._group_names(inputs))
        return self.system.D[np.ix_(oo, ii)]

    def _group_names(self, groups: str | Sequence[str]) -> list[str]:
        groups = [groups] if isinstance(groups, str) else list(groups)
        names: list[str] = []
        for g in groups:
            if g not in GROUPS_IN + GROUPS_OUT:
                raise ChannelError(f"unknown channel group {g!r}; expected one of "
                                   f"{list(GROUPS_IN + GROUPS_OUT)}")
            names += getattr(self, g)
        return names

    def _B(self, group: str) -> np.ndarray:
        return self.system.B[:, self.system.input_index(getattr(self, group))]

    def _C(self, group: str) -> np.ndarray:
        return self.system.C[self.system.output_index(getattr(self, group)), :]

    A = property(lambda self: self.system.A, doc="State matrix A.")
    B1 = property(lambda self: self._B("w"), doc="Disturbance input matrix B1.")
    B2 = property(lambda self: self._B("u"), doc="Control input matrix B2.")
    C1 = property(lambda self: self._C("z"), doc="Performance output matrix C1.")
    C2 = property(lambda self: self._C("y"), doc="Measurement output matrix C2.")
    D11 = property(lambda self: self.block("z", "w"), doc="Feedthrough w -> z.")
    D12 = property(lambda self: self.block("z", "u"), doc="Feedthrough u -> z.")
    D21 = property(lambda self: self.block("y", "w"), doc="Feedthrough w -> y.")
    D22 = property(lambda self: self.block("y", "u"), doc="Feedthrough u -> y.")

    def parameter(self, name: str) -> PlantParameter:
        """The plant parameter called ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p
        raise ChannelError(f"plant {self.name!r}: no parameter named {name!r}; available: "
                           f"{[p.name for p in self.parameters]}")

    def __repr__(self) -> str:
        return (f"Plant({self.name!r}, states={self.n_states}, w={len(self.w)}, u={len(self.u)}, "
                f"z={len(self.z)}, y={len(self.y)}, "
                f"parameters={[p.name for p in self.parameters]})")

    # ------------------------------------------------------------------ transformations
    def with_parameters(self, values: Mapping[str, float] | None = None, *,
                        normalized: bool = False) -> "Plant":
        """Close parameter channels (upper LFT). Parameters not listed close at nominal.

        Parameters
        ----------
        values : mapping name -> value
            Physical values (or normalized deltas if ``normalized``).
        """
        values = dict(values or {})
        unknown = set(values) - {p.name for p in self.parameters}
        if unknown:
            raise ChannelError(f"plant {self.name!r}: unknown parameters {sorted(unknown)}; "
                               f"available: {[p.name for p in self.parameters]}")
        sys = self.system
        for p in self.parameters:
            v = values.get(p.name)
            delta = 0.0 if v is None else (float(v) if normalized else p.to_delta(v))
            if normalized and not -1.0 <= delta <= 1.0:
                raise ChannelError(f"parameter {p.name!r}: normalized value {delta} is outside "
                                   "[-1, 1]")
            sys = connect(sys, p.block(delta))
        meta = dict(self.metadata)
        meta["closed_parameters"] = {p.name: (values.get(p.name, p.nominal) if not normalized
                                              else p.to_value(values.get(p.name, 0.0)))
                                     for p in self.parameters}
        return Plant(sys, self.w, self.u, self.z, self.y, metadata=meta)

    def select(self, w: Sequence[str] | None = None, z: Sequence[str] | None = None) -> "Plant":
        """Keep only some disturbances and performance outputs (by name)."""
        w = self.w if w is None else tuple(w)
        z = self.z if z is None else tuple(z)
        ins = list(w) + list(self.u) + list(self.w_delta)
        outs = list(z) + list(self.y) + list(self.z_delta)
        return Plant(self.system.subsystem(ins, outs), w, self.u, z, self.y, self.w_delta,
                     self.z_delta, self.parameters, self.metadata)

    def closed_loop(self, controller: System, *, keep_parameters: bool = False) -> System:
        """Lower LFT with ``controller`` (inputs among ``y``, outputs among ``u``, by name).

        Controls the controller does not drive are left at zero and measurements it does not
        read are ignored. Returns the system from ``w`` to ``z`` (plus ``w_delta -> z_delta`` if
        ``keep_parameters``; otherwise those channels are dropped, i.e. ``delta = 0``).
        """
        extra_u = [n for n in controller.outputs if n not in self.u]
        extra_y = [n for n in controller.inputs if n not in self.y]
        if extra_u or extra_y:
            raise ChannelError(
                f"plant {self.name!r}: controller {controller.name!r} uses signals that are not "
                f"plant controls/measurements: outputs {extra_u} (expected among u = "
                f"{list(self.u)}), inputs {extra_y} (expected among y = {list(self.y)})")
        cl = connect(self.system, controller)
        ins = list(self.w) + (list(self.w_delta) if keep_parameters else [])
        outs = list(self.z) + (list(self.z_delta) if keep_parameters else [])
        return cl.subsystem(ins, outs, name=f"{self.name}*{controller.name}".strip("*"))

    def to_control(self):
        """The plant's :class:`System` as a :class:`control.StateSpace` (names kept)."""
        return self.system.to_control()

    @classmethod
    def from_control(cls, sys, *, w: Sequence[str], u: Sequence[str], z: Sequence[str],
                     y: Sequence[str], name: str | None = None) -> "Plant":
        """Build from a :class:`control.StateSpace` by naming the signals of each group."""
        system = System.from_control(sys, name=name)
        return cls(system, tuple(w), tuple(u), tuple(z), tuple(y))

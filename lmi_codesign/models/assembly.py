"""Assembly of substructures by their ports: accelerations go down, loads go up.

The blocks (hub, TITOP segments, payload, any named :class:`System`) are stacked as
``x' = A x + B u, y = C x + D u`` and closed with ``u = H y + G w``, where ``H`` holds the port
connections and ``G`` maps the external inputs (:doc:`/titop`):

.. math::

    X = (I - H D)^{-1},\\quad A_{cl} = A + B X H C,\\quad B_{cl} = B X G,\\quad
    C_{cl} = C + D X H C,\\quad D_{cl} = D X G .

A port connection of a parent's downstream port to a child's upstream port, with the child's
frame turned by ``alpha``, imposes ``a_child = R(alpha)' a_parent`` and
``W_parent = R(alpha) W_child`` (:doc:`/titop`). The loop is well posed when the hub mass
and the segments' residual masses are positive definite; the builder checks it.

Any tree of blocks can be assembled (several appendages on one hub); :func:`build_chain` is the
common series case. :meth:`Assembly.relative_displacement` gives the strain-only displacement of
a point relative to the root frame (:doc:`/titop`, tip misalignment), summing the
deflection outputs of the blocks on the path from the root.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence, Union

import numpy as np

from ..errors import ChannelError, ModelError
from ..systems import System, stacked_matrices
from ..tolerances import WELL_POSED_COND
from .fe import planar_rotation
from .ports import DOWNSTREAM, UPSTREAM, Port, Substructure
from .rigid import kinematic_transport

__all__ = ["Assembly", "Connection", "build_chain", "SignalSpec"]

#: An external signal: one block signal name, a mapping ``{block signal: gain}`` or a sequence
#: of ``(block signal, gain)`` pairs (a linear combination).
SignalSpec = Union[str, Mapping[str, float], Sequence[tuple[str, float]]]


def _spec(spec: SignalSpec, what: str) -> dict[str, float]:
    if isinstance(spec, str):
        return {spec: 1.0}
    items = spec.items() if isinstance(spec, Mapping) else spec
    out: dict[str, float] = {}
    try:
        for sig, gain in items:
            out[str(sig)] = out.get(str(sig), 0.0) + float(gain)
    except (TypeError, ValueError) as exc:
        raise ChannelError(f"{what}: expected a signal name, a mapping {{signal: gain}} or "
                           f"(signal, gain) pairs, found {spec!r}") from exc
    return out


@dataclass(frozen=True)
class Connection:
    """A port connection: ``parent.parent_port`` (downstream) to ``child.child_port`` (upstream)."""

    parent: str
    parent_port: str
    child: str
    child_port: str
    angle: float = 0.0


class Assembly:
    """A builder of multibody models from blocks and port connections.

    Typical use::

        asm = Assembly("elmo")
        asm.add(hub_block(RigidHub()))
        asm.add(titop_segment(seg, name="seg1"))
        asm.connect("hub.P1", "seg1.P")
        sys = asm.build(inputs={"T": "hub.W_ext[t]"}, outputs={"aG": "hub.a_G[t]"})

    The first block added without a parent is the root of the frame bookkeeping
    (:meth:`placement`); other blocks without parents are legal (e.g. a signal block) but have
    no placement.
    """

    def __init__(self, name: str = "assembly") -> None:
        self.name = str(name)
        self._blocks: dict[str, Substructure | System] = {}
        self._connections: list[Connection] = []
        self._links: list[tuple[str, str, float]] = []

    # ------------------------------------------------------------------ construction
    def add(self, block: Substructure | System) -> "Assembly":
        """Add a block (a :class:`Substructure` or a plain named :class:`System`)."""
        name = block.name
        if not name:
            raise ChannelError(f"assembly {self.name!r}: blocks must have a name")
        if name in self._blocks:
            raise ChannelError(f"assembly {self.name!r}: a block named {name!r} already exists")
        self._blocks[name] = block
        return self

    def _system(self, block: Substructure | System) -> System:
        return block.system if isinstance(block, Substructure) else block

    def _port(self, ref: str) -> tuple[str, Port]:
        if "." not in ref:
            raise ChannelError(f"assembly {self.name!r}: expected a port as 'block.port', "
                               f"found {ref!r}")
        bname, pname = ref.rsplit(".", 1)
        if bname not in self._blocks:
            raise ChannelError(f"assembly {self.name!r}: no block {bname!r}; blocks: "
                               f"{list(self._blocks)}")
        block = self._blocks[bname]
        if not isinstance(block, Substructure):
            raise ChannelError(f"assembly {self.name!r}: block {bname!r} is a plain system "
                               "without mechanical ports")
        return bname, block.port(pname)

    def connect(self, parent: str, child: str, angle: float = 0.0) -> "Assembly":
        """Connect ``parent`` ('block.port', downstream) to ``child`` ('block.port', upstream).

        ``angle`` [rad] is the rotation of the child's frame relative to the parent's.

        Raises
        ------
        ChannelError
            Unknown block or port.
        ModelError
            Incompatible ports (two downstream or two upstream ports, different sizes), a port
            already used, a second parent for a block, or a connection that closes a loop.
        """
        pb, pp = self._port(parent)
        cb, cp = self._port(child)
        if pp.kind != DOWNSTREAM or cp.kind != UPSTREAM:
            raise ModelError(
                f"assembly {self.name!r}: incompatible ports {parent!r} ({pp.kind}) -> {child!r} "
                f"({cp.kind}); expected a downstream port (acceleration out, wrench in) connected "
                f"to an upstream port (acceleration in, wrench out)")
        if pp.size != cp.size:
            raise ModelError(f"assembly {self.name!r}: incompatible ports {parent!r} "
                             f"({pp.size} components) and {child!r} ({cp.size} components)")
        if not np.isfinite(angle):
            raise ModelError(f"assembly {self.name!r}: connection angle must be finite")
        for c in self._connections:
            if (c.parent, c.parent_port) == (pb, pp.name):
                raise ModelError(f"assembly {self.name!r}: port {parent!r} is already connected "
                                 f"to {c.child}.{c.child_port}")
            if c.child == cb:
                raise ModelError(f"assembly {self.name!r}: block {cb!r} already has a parent "
                                 f"({c.parent}.{c.parent_port}); assemblies are trees")
        anc = pb
        while True:
            if anc == cb:
                raise ModelError(f"assembly {self.name!r}: connecting {parent!r} -> {child!r} "
                                 "would close a kinematic loop; assemblies are trees")
            up = self._parent(anc)
            if up is None:
                break
            anc = up.parent
        self._connections.append(Connection(pb, pp.name, cb, cp.name, float(angle)))
        return self

    def link(self, output: str, input: str, gain: float = 1.0) -> "Assembly":
        """Feed a block output into a block input (``input += gain * output``)."""
        self._links.append((str(output), str(input), float(gain)))
        return self

    def _parent(self, block: str) -> Connection | None:
        for c in self._connections:
            if c.child == block:
                return c
        return None

    @property
    def connections(self) -> tuple[Connection, ...]:
        return tuple(self._connections)

    @property
    def blocks(self) -> tuple[str, ...]:
        return tuple(self._blocks)

    def block(self, name: str) -> Substructure | System:
        if name not in self._blocks:
            raise ChannelError(f"assembly {self.name!r}: no block {name!r}")
        return self._blocks[name]

    # ------------------------------------------------------------------ geometry
    def placement(self, block: str) -> tuple[np.ndarray, float]:
        """Origin (root frame) and angle of a block's frame, following the connections."""
        b = self.block(block)
        c = self._parent(block)
        if c is None:
            return np.zeros(2), 0.0
        p_origin, p_angle = self.placement(c.parent)
        parent = self._blocks[c.parent]
        assert isinstance(parent, Substructure) and isinstance(b, Substructure)
        Rp = planar_rotation(p_angle)[:2, :2]
        joint = p_origin + Rp @ np.asarray(parent.port(c.parent_port).position)
        angle = p_angle + c.angle
        Rc = planar_rotation(angle)[:2, :2]
        origin = joint - Rc @ np.asarray(b.port(c.child_port).position)
        return origin, angle

    def port_position(self, ref: str) -> np.ndarray:
        """Root-frame position of a port 'block.port'."""
        bname, port = self._port(ref)
        origin, angle = self.placement(bname)
        return origin + planar_rotation(angle)[:2, :2] @ np.asarray(port.position)

    def relative_displacement(self, ref: str) -> list[dict[str, float]]:
        """Strain-only displacement ``[dx, dy, dphi]`` of port ``ref`` relative to the root frame.

        Returns three linear combinations of block outputs (for :meth:`build`'s ``outputs``):
        ``sum_B tau_{X P_B} R_B d_B`` over the blocks B on the path from the root, with ``d_B``
        the deflection outputs of B's downstream port on the path (blocks without deflection
        outputs, like the hub, are rigid).
        """
        bname, port = self._port(ref)
        X = self.port_position(ref)
        rows: list[dict[str, float]] = [{}, {}, {}]
        cur, cur_port = bname, port
        while True:
            if cur_port.deflection:
                pos = self.port_position(f"{cur}.{cur_port.name}")
                _, ang = self.placement(cur)
                M = kinematic_transport(X - pos) @ planar_rotation(ang)
                for i in range(3):
                    for j, sig in enumerate(cur_port.deflection):
                        if M[i, j] != 0.0:
                            rows[i][sig] = rows[i].get(sig, 0.0) + float(M[i, j])
            c = self._parent(cur)
            if c is None:
                break
            parent = self._blocks[c.parent]
            assert isinstance(parent, Substructure)
            cur, cur_port = c.parent, parent.port(c.parent_port)
        return rows

    # ------------------------------------------------------------------ closure
    def build(self, inputs: Mapping[str, SignalSpec] | None = None,
              outputs: Mapping[str, SignalSpec] | None = None, *, name: str | None = None
              ) -> System:
        """Close the connections and return the assembled :class:`System`.

        Parameters
        ----------
        inputs : mapping external name -> signal spec, optional
            External inputs as combinations of block inputs (which may also be internally
            driven: the external signal then adds to the internal one). Block inputs that are
            neither connected nor listed are held at zero. ``None`` exposes every block input
            that is not internally driven, under its own name.
        outputs : mapping external name -> signal spec, optional
            Outputs as combinations of block outputs; ``None`` exposes every block output.

        Raises
        ------
        ChannelError
            A spec names a signal that no block has (or has in the other direction).
        ModelError
            The interconnection is not well posed (``I - H D`` singular).
        """
        systems, in_names, out_names = self._block_systems()
        ii = {n: k for k, n in enumerate(in_names)}
        oi = {n: k for k, n in enumerate(out_names)}
        A, B, C, D = stacked_matrices(systems)
        states = [st for s in systems for st in s.states]
        H, driven = self._loop_gains(ii, oi)
        if inputs is None:
            inputs = {n: n for n in in_names if n not in driven}
        G = self._input_map(inputs, ii)
        if outputs is None:
            outputs = {n: n for n in out_names}
        S = self._output_map(outputs, oi)
        Acl, Bcl, Ccl, Dcl = self._close(A, B, C, D, H, G, S)
        return System(Acl, Bcl, Ccl, Dcl, list(inputs), list(outputs), states,
                      self.name if name is None else name)

    def _block_systems(self) -> tuple[list[System], list[str], list[str]]:
        """The blocks' systems and their input and output names (checked unique)."""
        systems = [self._system(b) for b in self._blocks.values()]
        in_names = [n for s in systems for n in s.inputs]
        out_names = [n for s in systems for n in s.outputs]
        for kind, names in (("input", in_names), ("output", out_names)):
            if len(set(names)) != len(names):
                dup = sorted({n for n in names if names.count(n) > 1})
                raise ChannelError(f"assembly {self.name!r}: block {kind}s {dup} are not unique")
        return systems, in_names, out_names

    def _loop_gains(self, ii: Mapping[str, int], oi: Mapping[str, int]
                    ) -> tuple[np.ndarray, set[str]]:
        """The gain ``H`` from block outputs to block inputs (connections and links), and the
        block inputs it drives."""
        H = np.zeros((len(ii), len(oi)))
        driven: set[str] = set()
        for c in self._connections:
            pp = self._blocks[c.parent].port(c.parent_port)   # type: ignore[union-attr]
            cp = self._blocks[c.child].port(c.child_port)     # type: ignore[union-attr]
            R = planar_rotation(c.angle) if pp.size == 3 else np.eye(pp.size)
            for i, sin in enumerate(cp.acceleration):
                for j, sout in enumerate(pp.acceleration):
                    H[ii[sin], oi[sout]] += R[j, i]                 # a_child = R' a_parent
            for i, sin in enumerate(pp.wrench):
                for j, sout in enumerate(cp.wrench):
                    H[ii[sin], oi[sout]] += R[i, j]                 # W_parent = R W_child
            driven.update(cp.acceleration)
            driven.update(pp.wrench)
        for sout, sin, gain in self._links:
            if sout not in oi:
                raise ChannelError(f"assembly {self.name!r}: link source {sout!r} is not a block "
                                   "output")
            if sin not in ii:
                raise ChannelError(f"assembly {self.name!r}: link target {sin!r} is not a block "
                                   "input")
            H[ii[sin], oi[sout]] += gain
            driven.add(sin)
        return H, driven

    def _input_map(self, inputs: Mapping[str, SignalSpec], ii: Mapping[str, int]) -> np.ndarray:
        """The gain ``G`` from the external inputs to the block inputs."""
        ext_names = list(inputs)
        G = np.zeros((len(ii), len(ext_names)))
        for k, ename in enumerate(ext_names):
            for sig, gain in _spec(inputs[ename], f"assembly input {ename!r}").items():
                if sig not in ii:
                    raise ChannelError(f"assembly {self.name!r}: external input {ename!r} refers "
                                       f"to {sig!r}, which is not a block input")
                G[ii[sig], k] += gain
        return G

    def _output_map(self, outputs: Mapping[str, SignalSpec], oi: Mapping[str, int]
                    ) -> np.ndarray:
        """The gain ``S`` from the block outputs to the external outputs."""
        out_ext = list(outputs)
        S = np.zeros((len(out_ext), len(oi)))
        for k, oname in enumerate(out_ext):
            for sig, gain in _spec(outputs[oname], f"assembly output {oname!r}").items():
                if sig not in oi:
                    raise ChannelError(f"assembly {self.name!r}: output {oname!r} refers to "
                                       f"{sig!r}, which is not a block output")
                S[k, oi[sig]] += gain
        return S

    def _close(self, A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
               H: np.ndarray, G: np.ndarray, S: np.ndarray
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Solve the loop ``u = H y + G w`` around the stacked blocks: the closed-loop matrices."""
        N, m = A.shape[0], B.shape[1]
        # The loop mixes units (m/s^2, rad/s^2, N, N m) and masses from grams to tonnes:
        # equilibrate it (Ruiz scaling) before solving; for ELMO this takes its condition
        # number from ~2e6 to ~2e2.
        Mloop, r_sc, c_sc = _equilibrate(np.eye(m) - H @ D)
        cond = np.linalg.cond(Mloop) if m else 1.0
        if not np.isfinite(cond) or cond > WELL_POSED_COND:
            raise ModelError(f"assembly {self.name!r}: the interconnection is not well posed "
                             f"(I - H D, equilibrated, has condition number {cond:.3g}); check "
                             "that masses are positive and that no acceleration loop is closed "
                             "twice")
        X = c_sc[:, None] * np.linalg.solve(Mloop, r_sc[:, None] * np.hstack([H @ C, G]))
        XHC, XG = X[:, :N], X[:, N:]
        Acl = A + B @ XHC
        Bcl = B @ XG
        Ccl = S @ (C + D @ XHC)
        Dcl = S @ (D @ XG)
        return Acl, Bcl, Ccl, Dcl


def _equilibrate(M: np.ndarray, sweeps: int = 20) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Ruiz equilibration ``R M C`` (rows and columns of unit max-norm); returns it, R, C.

    D. Ruiz, "A scaling algorithm to equilibrate both rows and columns norms in matrices",
    Rutherford Appleton Laboratory report RAL-TR-2001-034, 2001. Scale factors are powers of 2
    so that the scaling itself is exact in floating point.
    """
    r = np.ones(M.shape[0])
    c = np.ones(M.shape[1])
    S = M.copy()
    for _ in range(sweeps):
        rn = np.max(np.abs(S), axis=1)
        cn = np.max(np.abs(S), axis=0)
        if np.all(np.abs(rn - 1) < 0.5) and np.all(np.abs(cn - 1) < 0.5):
            break
        dr = np.exp2(-np.round(0.5 * np.log2(np.where(rn > 0, rn, 1.0))))
        dc = np.exp2(-np.round(0.5 * np.log2(np.where(cn > 0, cn, 1.0))))
        S = S * dr[:, None] * dc[None, :]
        r *= dr
        c *= dc
    return S, r, c


def build_chain(root: Substructure, blocks: Sequence[Substructure],
                leaf: Substructure | None = None, *, root_port: str | None = None,
                angles: Sequence[float] | None = None, name: str = "chain") -> Assembly:
    """An :class:`Assembly` of ``root -> blocks[0] -> ... -> blocks[-1] -> leaf`` in series.

    Each block's downstream port ``Q`` (its only downstream port) feeds the next block's upstream
    port. ``root_port`` defaults to the root's first downstream port; ``angles[i]`` turns block
    i relative to its parent (default 0, a straight chain).
    """
    asm = Assembly(name)
    asm.add(root)
    downs = [p for p in root.ports if p.kind == DOWNSTREAM]
    if root_port is None:
        if not downs:
            raise ModelError(f"build_chain: root {root.name!r} has no downstream port")
        root_port = downs[0].name
    if angles is None:
        angles = [0.0] * len(blocks)
    if len(angles) != len(blocks):
        raise ModelError(f"build_chain: expected {len(blocks)} angles, found {len(angles)}")
    parent = f"{root.name}.{root_port}"
    for blk, ang in zip(blocks, angles):
        asm.add(blk)
        up = blk.upstream_port()
        if up is None:
            raise ModelError(f"build_chain: block {blk.name!r} has no upstream port")
        asm.connect(parent, f"{blk.name}.{up.name}", ang)
        dn = [p for p in blk.ports if p.kind == DOWNSTREAM]
        if len(dn) != 1:
            raise ModelError(f"build_chain: block {blk.name!r} must have exactly one downstream "
                             f"port, found {len(dn)}")
        parent = f"{blk.name}.{dn[0].name}"
    if leaf is not None:
        asm.add(leaf)
        up = leaf.upstream_port()
        if up is None:
            raise ModelError(f"build_chain: leaf {leaf.name!r} has no upstream port")
        asm.connect(parent, f"{leaf.name}.{up.name}")
    return asm

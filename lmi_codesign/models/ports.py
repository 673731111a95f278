"""Substructure blocks with mechanical ports (accelerations down, loads up).

A *port* is a point of a block where it connects to another block, in the planar TITOP
convention (:doc:`/titop`): the acceleration vector ``a = [x'', y'', theta'']`` travels
from the parent to the child and the wrench ``W = [F_x, F_y, T_z]`` from the child to the parent.

* An **upstream** port (``P`` of a beam segment, the attachment of a payload) connects the block
  to its parent: its acceleration signals are block *inputs*, its wrench signals are block
  *outputs* (the wrench the block applies on its parent).
* A **downstream** port (``Q`` of a segment, an attachment point of a hub) connects the block to
  a child: its acceleration signals are block *outputs*, its wrench signals are block *inputs*
  (the wrench the child applies on the block).

A downstream port may also name *deflection* outputs: the strain-only displacement of the port
relative to the frame of the block's upstream port (zero for rigid blocks), which the assembly
sums into relative displacements such as the ELMO tip misalignment.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from ..errors import ChannelError, ModelError
from ..systems import System

__all__ = ["Port", "Substructure", "UPSTREAM", "DOWNSTREAM", "AXES"]

UPSTREAM = "upstream"
DOWNSTREAM = "downstream"
#: Component labels of planar port vectors.
AXES = ("x", "y", "t")


def port_signals(block: str, quantity: str, port: str) -> tuple[str, str, str]:
    """Names ``block.quantity_port[x|y|t]`` of a planar port vector."""
    return tuple(f"{block}.{quantity}_{port}[{a}]" for a in AXES)  # type: ignore[return-value]


@dataclass(frozen=True)
class Port:
    """A mechanical port of a substructure.

    Parameters
    ----------
    name : str
        Port name within its block (``"P"``, ``"Q"``, ``"P1"``...).
    kind : {"upstream", "downstream"}
        Which way the block connects through it (see the module docstring).
    acceleration, wrench : tuple of str
        Names of the block signals carrying ``[x'', y'', theta'']`` and ``[F_x, F_y, T_z]``.
    position : (float, float)
        Location of the port in the block frame [m].
    deflection : tuple of str
        Downstream ports only: outputs giving the strain-only displacement ``[dx, dy, dphi]``
        of the port relative to the block's upstream frame (empty for a rigid block).
    """

    name: str
    kind: str
    acceleration: tuple[str, ...]
    wrench: tuple[str, ...]
    position: tuple[float, float] = (0.0, 0.0)
    deflection: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in (UPSTREAM, DOWNSTREAM):
            raise ModelError(f"port {self.name!r}: kind must be 'upstream' or 'downstream', "
                             f"found {self.kind!r}")
        for f in ("acceleration", "wrench", "deflection"):
            object.__setattr__(self, f, tuple(getattr(self, f)))
        object.__setattr__(self, "position", tuple(float(v) for v in self.position))
        if len(self.acceleration) != len(self.wrench) or not self.acceleration:
            raise ModelError(f"port {self.name!r}: expected as many acceleration as wrench "
                             f"signals, found {len(self.acceleration)} and {len(self.wrench)}")
        if self.deflection and (self.kind != DOWNSTREAM
                                or len(self.deflection) != len(self.acceleration)):
            raise ModelError(f"port {self.name!r}: deflection outputs belong to downstream ports "
                             f"and must match the acceleration size")

    @property
    def size(self) -> int:
        """Number of components (3 for planar ports)."""
        return len(self.acceleration)


@dataclass(frozen=True, eq=False)
class Substructure:
    """A block of a multibody model: a :class:`System` plus its mechanical ports.

    The system's signal names are global (prefixed by the block name by the builders of this
    package) so that blocks can be stacked without renaming.

    Raises
    ------
    ChannelError
        If a port names a signal the system lacks, or a signal with the wrong direction.
    """

    system: System
    ports: tuple[Port, ...]
    kind: str = "block"
    metadata: Mapping[str, object] = field(default_factory=dict)

    def __post_init__(self) -> None:
        object.__setattr__(self, "ports", tuple(self.ports))
        ins, outs = set(self.system.inputs), set(self.system.outputs)
        seen = set()
        for p in self.ports:
            if p.name in seen:
                raise ChannelError(f"block {self.name!r}: port {p.name!r} appears twice")
            seen.add(p.name)
            a_set, w_set = (ins, outs) if p.kind == UPSTREAM else (outs, ins)
            for sig, where, what in ([(s, a_set, "acceleration") for s in p.acceleration]
                                     + [(s, w_set, "wrench") for s in p.wrench]
                                     + [(s, outs, "deflection") for s in p.deflection]):
                if sig not in where:
                    direction = "an input" if where is ins else "an output"
                    raise ChannelError(f"block {self.name!r}, port {p.name!r}: {what} signal "
                                       f"{sig!r} must be {direction} of the block's system")

    @property
    def name(self) -> str:
        return self.system.name

    def port(self, name: str) -> Port:
        """The port called ``name`` (raises :class:`ChannelError` listing the ports)."""
        for p in self.ports:
            if p.name == name:
                return p
        raise ChannelError(f"block {self.name!r} has no port {name!r}; ports: "
                           f"{[p.name for p in self.ports]}")

    def upstream_port(self) -> Port | None:
        """The block's upstream port (None for a root block such as a hub)."""
        ups = [p for p in self.ports if p.kind == UPSTREAM]
        return ups[0] if ups else None

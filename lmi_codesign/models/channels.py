"""Making a :class:`~lmi_codesign.plants.Plant` from a model's full system by picking channels.

Each control strategy and requirement uses different signals of the same physical model, and a
signal may be needed twice (the tip misalignment as a measurement *and* a performance output;
a torque as a control *and* a disturbance). :func:`make_plant` selects the signals of each group
and duplicates a signal that appears in two groups: the copy in ``w`` is named ``w_<name>`` and
the copy in ``z`` is named ``z_<name>`` (controls and measurements keep their physical names,
since controllers connect to them by name).
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np

from ..errors import ChannelError
from ..plants import Plant, PlantParameter
from ..systems import System

__all__ = ["make_plant"]


def make_plant(system: System, *, w: Sequence[str], u: Sequence[str], z: Sequence[str],
               y: Sequence[str], parameters: Sequence[PlantParameter] = (),
               name: str | None = None, metadata: Mapping[str, object] | None = None) -> Plant:
    """A :class:`Plant` from the named signals of ``system``.

    Parameters
    ----------
    system : System
        The full model (all signals).
    w, u, z, y : sequence of str
        Disturbances, controls, performance outputs, measurements (signal names of
        ``system``). A name in both ``w`` and ``u`` (or ``z`` and ``y``) is duplicated; its
        ``w``/``z`` copy is renamed ``w_<name>``/``z_<name>``.
    parameters : sequence of PlantParameter
        Parameters kept open; their ``inputs``/``outputs`` become the ``w_delta``/``z_delta``
        groups. Parameters not listed must have been closed beforehand (their channels are
        simply not selected, i.e. ``delta = 0``).

    Raises
    ------
    ChannelError
        Unknown or repeated signal names, or a parameter channel also listed in w/u/z/y.
    """
    w, u, z, y = (list(g) for g in (w, u, z, y))
    for g, names in (("w", w), ("u", u), ("z", z), ("y", y)):
        if len(set(names)) != len(names):
            raise ChannelError(f"make_plant: group {g!r} lists a signal twice: {names}")
    wd = [n for p in parameters for n in p.inputs]
    zd = [n for p in parameters for n in p.outputs]
    clash = (set(wd) & set(w + u)) | (set(zd) & set(z + y))
    if clash:
        raise ChannelError(f"make_plant: parameter channels {sorted(clash)} cannot also be "
                           "listed in w, u, z or y")
    ii = system.input_index(w + u + wd)
    oi = system.output_index(z + y + zd)
    w_names = [f"w_{n}" if n in u else n for n in w]
    z_names = [f"z_{n}" if n in y else n for n in z]
    ins = w_names + u + wd
    outs = z_names + y + zd
    for kind, names in (("input", ins), ("output", outs)):
        if len(set(names)) != len(names):
            raise ChannelError(f"make_plant: duplicated {kind} names after renaming: {names}")
    sub = System(system.A, system.B[:, ii], system.C[oi, :], system.D[np.ix_(oi, ii)], ins, outs,
                 system.states, system.name if name is None else name)
    return Plant(sub, tuple(w_names), tuple(u), tuple(z_names), tuple(y), tuple(wd), tuple(zd),
                 tuple(parameters), dict(metadata or {}))

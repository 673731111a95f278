"""Channel plant sets: the plants a robust certificate is about, in one JSON file.

Format ``lmi_codesign.channel-plants/1`` (JSON only; :func:`write_channel_plants`,
:func:`read_channel_plants`): ``{"format": ..., "channels": {name: plant}}``, each plant in the
package's full form (:mod:`lmi_codesign.io`, format 3) with its parameter channel
(``groups.w_delta``/``z_delta`` and ``parameters``). ``lmi-codesign verify CERT --plant FILE``
compares a robust certificate's channel plants with such a file; the ELMO report writes one
next to each robust certificate.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import strictread
from .errors import ChannelError, InputFormatError
from .io import load_fields, plant_from_dict, plant_to_dict
from .plants import Plant

__all__ = ["CHANNEL_PLANTS_FORMAT", "read_channel_plants", "write_channel_plants",
           "is_channel_plant_file", "channel_lfr_blocks"]

CHANNEL_PLANTS_FORMAT = "lmi_codesign.channel-plants/1"


def write_channel_plants(plants: Mapping[str, Plant], path: str | Path) -> Path:
    """Write a channel plant set (module docstring) as JSON; returns the path."""
    path = Path(path)
    if path.suffix.lower() != ".json":
        raise InputFormatError(f"{path}: a channel plant set is written as .json, found suffix "
                               f"{path.suffix!r}")
    if not plants:
        raise InputFormatError(f"{path}: expected at least one channel plant")
    data = {"format": CHANNEL_PLANTS_FORMAT,
            "channels": {str(n): plant_to_dict(p) for n, p in plants.items()}}
    path.write_text(json.dumps(data, indent=1, allow_nan=False) + "\n", encoding="utf-8")
    return path


def is_channel_plant_file(path: str | Path) -> bool:
    """True when ``path`` is a readable JSON object whose ``format`` is a channel plant set."""
    path = Path(path)
    if path.suffix.lower() != ".json" or not path.is_file():
        return False
    try:
        data = strictread.loads_json(path.read_text(encoding="utf-8"), str(path))
    except (OSError, UnicodeDecodeError, InputFormatError):
        return False
    return isinstance(data, dict) and data.get("format") == CHANNEL_PLANTS_FORMAT


def read_channel_plants(path: str | Path) -> dict[str, Plant]:
    """Read a channel plant set: ``{channel name: Plant}`` in the file's order.

    Every channel must be a plant with at least one open parameter; errors name the file and
    the channel (:class:`~lmi_codesign.errors.InputFormatError`).
    """
    path = Path(path)
    data = load_fields(path)
    strictread.check_keys(data, str(path), ("format", "channels"))
    if data["format"] != CHANNEL_PLANTS_FORMAT:
        raise InputFormatError(f"{path}: expected format {CHANNEL_PLANTS_FORMAT!r}, found "
                               f"{strictread.describe(data['format'])}")
    chans = data["channels"]
    if not isinstance(chans, dict) or not chans:
        raise InputFormatError(f"{path}: 'channels' must map channel names to plants, found "
                               f"{strictread.describe(chans)}")
    out = {}
    for name, fields in chans.items():
        where = f"{path}: channel {name!r}"
        if not isinstance(fields, dict):
            raise InputFormatError(f"{where}: expected a plant object, found "
                                   f"{strictread.describe(fields)}")
        plant = plant_from_dict(fields, name=str(fields.get("name", name)), where=where)
        if not plant.parameters:
            raise InputFormatError(f"{where}: expected a plant with its parameter channel "
                                   "(groups w_delta/z_delta and parameters), found none")
        out[name] = plant
    return out


def channel_lfr_blocks(plant: Plant, parameter: str) -> tuple[dict[str, Any], int]:
    """HIFOO blocks of ``plant`` with the parameter channel first in ``w`` and ``z``.

    Returns ``(blocks, k)``: the nine blocks, the signal names ``w, u, z, y`` (parameter
    channel first) and ``name``, and the size ``k`` of the parameter channel. The plant must
    have exactly this one parameter open (else :class:`~lmi_codesign.errors.ChannelError`).
    """
    names = [p.name for p in plant.parameters]
    if names != [parameter]:
        raise ChannelError(f"robust certificate: plant {plant.name!r} must have exactly the "
                           f"parameter {parameter!r} open, found parameters {names}")
    p = plant.parameter(parameter)
    sys = plant.system
    w = list(p.inputs) + list(plant.w)
    z = list(p.outputs) + list(plant.z)
    ii = sys.input_index(w)
    iu = sys.input_index(list(plant.u))
    oz = sys.output_index(z)
    oy = sys.output_index(list(plant.y))
    B, C, D = sys.B, sys.C, sys.D
    blocks = {"A": np.array(sys.A), "B1": B[:, ii], "B2": B[:, iu], "C1": C[oz], "C2": C[oy],
              "D11": D[np.ix_(oz, ii)], "D12": D[np.ix_(oz, iu)], "D21": D[np.ix_(oy, ii)],
              "D22": D[np.ix_(oy, iu)], "w": tuple(w), "u": tuple(plant.u), "z": tuple(z),
              "y": tuple(plant.y), "name": plant.name}
    return blocks, len(p.inputs)

"""The COMPleib benchmark plants shipped with the package.

Data: COMPleib 1.1, F. Leibfritz, "COMPleib: COnstrained Matrix-optimization Problem library",
Universität Trier, 2004 (see ``lmi_codesign/data/README.md``). The 34 problems of the
development subset are shipped; COMPleib assumes ``D22 = 0``.

Published static-output-feedback H-infinity values (HIFOO / hinfstruct with 5 starts, as listed
with the code of "Complexity of derivative-free policy optimization for structured H-infinity
control", NeurIPS 2023) are in :data:`PUBLISHED_SOF`.
"""

from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources

from .errors import InputFormatError
from .plants import Plant

__all__ = ["names", "load", "PUBLISHED_SOF"]

#: Published static-output-feedback gamma values: ``{name: {"HIFOO": g, "hinfstruct": g}}``.
PUBLISHED_SOF: dict[str, dict[str, float]] = {
    "AC15": {"HIFOO": 15.2919, "hinfstruct": 15.2},
    "HE4": {"HIFOO": 22.8382, "hinfstruct": 22.8},
}


@lru_cache(maxsize=1)
def _data() -> dict:
    text = resources.files("lmi_codesign.data").joinpath("compleib_dev.json").read_text()
    return json.loads(text)


def names() -> list[str]:
    """Names of the shipped COMPleib problems, in file order."""
    return list(_data())


def load(name: str) -> Plant:
    """The COMPleib problem ``name`` as a :class:`~lmi_codesign.plants.Plant`.

    Channels are named ``w[i], u[i], z[i], y[i]``; ``D22 = 0``.
    """
    data = _data()
    key = name.upper()
    if key not in data:
        raise InputFormatError(f"unknown COMPleib problem {name!r}; shipped problems: "
                               f"{', '.join(data)}")
    d = data[key]
    return Plant.from_matrices(d["A"], d["B1"], d["B"], d["C1"], d["C"], d["D11"], d["D12"],
                               d["D21"], None, name=key,
                               metadata={"source": "COMPleib 1.1 (Leibfritz 2004)"})

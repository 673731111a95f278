"""The COMPleib benchmark plants shipped with the package.

Data: COMPleib 1.1, F. Leibfritz, "COMPleib: COnstrained Matrix-optimization Problem library",
Universität Trier, 2004 (see ``lmi_codesign/data/README.md``). The 34 continuous-time problems
of the development subset are shipped; COMPleib assumes ``D22 = 0``. Two discrete-time problems
are shipped too, marked with ``"Ts": -1`` (discrete, sampling period unspecified: COMPleib
labels REA4 and DIS5 "discrete model" and gives no period): :func:`names` leaves them out and
:func:`load` refuses them with a clear error, since the package handles continuous time only.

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

__all__ = ["names", "discrete_names", "load", "PUBLISHED_SOF"]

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
    """Names of the shipped continuous-time COMPleib problems, in file order."""
    return [k for k, v in _data().items() if v.get("Ts", 0) == 0]


def discrete_names() -> list[str]:
    """Names of the shipped discrete-time COMPleib problems (which :func:`load` refuses)."""
    return [k for k, v in _data().items() if v.get("Ts", 0) != 0]


def load(name: str) -> Plant:
    """The COMPleib problem ``name`` as a :class:`~lmi_codesign.plants.Plant`.

    Channels are named ``w[i], u[i], z[i], y[i]``; ``D22 = 0``.

    Raises
    ------
    InputFormatError
        For an unknown name, and for a discrete-time problem (:func:`discrete_names`).
    """
    data = _data()
    key = name.upper() if isinstance(name, str) else name
    if key not in data:
        raise InputFormatError(f"unknown COMPleib problem {name!r}; shipped problems: "
                               f"{', '.join(names())}")
    d = data[key]
    if d.get("Ts", 0) != 0:
        period = "unspecified" if d["Ts"] == -1 else f"{d['Ts']} s"
        raise InputFormatError(f"COMPleib {key} is a discrete-time model (sampling period "
                               f"{period}; COMPleib 1.1 labels it 'discrete model'); "
                               "lmi_codesign handles continuous-time models only")
    return Plant.from_matrices(d["A"], d["B1"], d["B"], d["C1"], d["C"], d["D11"], d["D12"],
                               d["D21"], None, name=key,
                               metadata={"source": "COMPleib 1.1 (Leibfritz 2004)"})

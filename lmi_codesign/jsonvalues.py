"""One convention for numbers in JSON outputs (summaries, ``--json``, reports).

JSON has no NaN or infinity. Everywhere in the package a number that goes to JSON is written by
:func:`json_number`: ``None`` (``null``) for a missing value or NaN, the strings ``"inf"`` and
``"-inf"`` for infinities (an infinite peak frequency is the feedthrough, an infinite norm an
unstable loop: both are information, not missing values), a Python float otherwise. Exact data
in certificates use their own exact encodings (:mod:`lmi_codesign.certify.format`).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

__all__ = ["json_number", "json_default"]


def json_number(x: Any) -> float | str | None:
    """A number for JSON: None for None/NaN, "inf"/"-inf" for infinities, else a float."""
    if x is None:
        return None
    x = float(x)
    if math.isnan(x):
        return None
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def json_default(o: Any) -> Any:
    """``json.dumps(..., default=json_default)``: numpy scalars and arrays, tuples, sets.

    Raises ``TypeError`` for anything else (an object that reaches JSON by mistake is an error,
    not a string).
    """
    if isinstance(o, np.generic):
        v = o.item()
        return json_number(v) if isinstance(v, float) else v
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (tuple, set, frozenset)):
        return list(o)
    raise TypeError(f"not JSON serializable: {type(o).__name__}")

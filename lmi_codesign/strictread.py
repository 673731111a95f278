"""Strict reading of input documents: the rules every file reader of the package shares.

The certificate formats (:mod:`lmi_codesign.certify.format`, checked by
:mod:`lmi_codesign.certify.verify` and :mod:`lmi_codesign.certify.robust.verify`) and the plant
and controller files (:mod:`lmi_codesign.io`) are read with the same rules, so that a document
means one thing to every reader, or is refused with a message naming the file and the field:

* **JSON text** (:func:`loads_json`): a duplicate key in any object is an error (Python's parser
  would silently keep the last one, so a document could show a reader one value and the program
  another); ``NaN``, ``Infinity`` and ``-Infinity`` literals are errors; nesting deeper than
  :data:`MAX_DEPTH` levels is an error (instead of a ``RecursionError`` deep in the parser).
* **sizes** (:func:`exact_int`): an exact integer in a stated range; a boolean, a string, a list
  or a fractional number is an error (``1.7`` is not silently truncated to 1). A float with an
  integral value (MATLAB stores every number as a double) and a 1x1 numeric array are accepted.
* **matrices** (:func:`numeric_matrix`): real numbers only, all rows of one length, finite, and
  at most :data:`MAX_MAGNITUDE` in magnitude; booleans are not read as 0/1.
* **objects** (:func:`check_keys`): exactly the documented members; an unknown member is an
  error, so that nothing a person reads in a certificate is outside both the checks and the
  format's documentation.

A reader that finds a document unreadable raises an :class:`~lmi_codesign.errors.InputFormatError`
(a subclass of ``ValueError``); the command-line programs report it as *bad input* or
*unreadable* with exit code 2, never with a traceback. A document that is readable but whose
integrity digest or proof does not check is *rejected* (exit code 1) -- the order of the checks
in the certificate verifiers is: readable first (every member decoded), then the digest, then
the proofs. This module imports only the standard library, numpy and the package's exception
classes, so that the independent verifiers can use it.
"""

from __future__ import annotations

import json
import math
import numbers
from typing import Any, Callable, Collection, Type

import numpy as np

from .errors import InputFormatError

__all__ = ["MAX_DEPTH", "MAX_MAGNITUDE", "loads_json", "exact_int", "numeric_matrix",
           "check_keys", "describe"]

#: Deepest nesting of arrays and objects accepted in a JSON document (the package's own
#: documents nest at most 8 levels).
MAX_DEPTH = 64
#: Largest magnitude of a matrix entry (squares of the data, as in ``C^T C`` or ``gamma^2``,
#: must stay finite in float64; physical models are many orders of magnitude below this).
MAX_MAGNITUDE = 1e150


class _Duplicate(Exception):
    pass


def describe(value: Any, limit: int = 60) -> str:
    """A short description of a value for an error message (type and a clipped repr)."""
    text = repr(value)
    if len(text) > limit:
        text = text[:limit] + "..."
    return f"{type(value).__name__} {text}"


def _pairs(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in pairs:
        if key in out:
            raise _Duplicate(key)
        out[key] = value
    return out


def _no_constant(name: str) -> Any:
    raise InputFormatError(f"the JSON literal {name} is not allowed (non-finite numbers are "
                           "refused)")


def _depth(value: Any, limit: int) -> int:
    """Nesting depth of a parsed document (iterative; stops counting at ``limit + 1``).

    Level by level, keeping only the containers of the next level; a list of numbers (a matrix
    row) is recognized from the set of its element types, built without a Python-level loop
    (a 1500 x 1500 matrix: 0.1 s, not 1.5 s as one stack operation per number took).
    """
    level = [value] if isinstance(value, (list, dict)) else []
    depth = 0
    while level and depth <= limit:
        depth += 1
        nxt = []
        for v in level:
            items = v.values() if isinstance(v, dict) else v
            kinds = set(map(type, items))
            if any(issubclass(k, (list, dict)) for k in kinds):
                nxt.extend(x for x in items if isinstance(x, (list, dict)))
        level = nxt
    return depth


def loads_json(text: str, where: str, error: Type[InputFormatError] = InputFormatError,
               max_depth: int = MAX_DEPTH) -> Any:
    """Parse JSON text under the rules of this module.

    Parameters
    ----------
    text : str
        The document.
    where : str
        Its name in messages (a file path).
    error : type
        The exception class raised (a subclass of :class:`InputFormatError`).
    max_depth : int
        Deepest nesting accepted.
    """
    try:
        doc = json.loads(text, object_pairs_hook=_pairs, parse_constant=_no_constant)
    except _Duplicate as exc:
        raise error(f"{where}: duplicate key {str(exc)!r} in a JSON object (each key may appear "
                    "once; a reader would otherwise see one value and the program another)"
                    ) from None
    except RecursionError:
        raise error(f"{where}: JSON nested too deeply (at most {max_depth} levels of arrays "
                    "and objects are read)") from None
    except ValueError as exc:  # JSONDecodeError, the constants, Python's limit on int digits
        raise error(f"{where}: not valid JSON ({exc})") from None
    if _depth(doc, max_depth) > max_depth:
        raise error(f"{where}: JSON nested too deeply (at most {max_depth} levels of arrays "
                    "and objects are read)")
    return doc


def exact_int(value: Any, where: str, minimum: int = 0, maximum: int | None = None,
              error: Type[InputFormatError] = InputFormatError) -> int:
    """An exact integer in ``[minimum, maximum]`` (module docstring for what is accepted)."""
    v = value
    if isinstance(v, np.ndarray):
        if v.size != 1 or v.dtype.kind not in "iuf":
            raise error(f"{where}: expected one integer, found an array of shape {v.shape} "
                        f"and type {v.dtype}")
        v = v.reshape(-1)[0]
    if isinstance(v, (bool, np.bool_)):
        raise error(f"{where}: expected an integer, found the boolean {bool(v)}")
    if isinstance(v, numbers.Integral):
        out = int(v)
    elif isinstance(v, numbers.Real) and not isinstance(v, bool):
        f = float(v)
        if not (math.isfinite(f) and f == math.floor(f)):
            raise error(f"{where}: expected an integer, found {f!r}")
        out = int(f)
    else:
        raise error(f"{where}: expected an integer, found {describe(v)}")
    if out < minimum or (maximum is not None and out > maximum):
        rng = f">= {minimum}" if maximum is None else f"in {minimum}..{maximum}"
        raise error(f"{where}: expected an integer {rng}, found {out}")
    return out


def _number(x: Any, where: str, error: Type[InputFormatError]) -> float:
    if isinstance(x, (bool, np.bool_)):
        raise error(f"{where}: expected a real number, found the boolean {bool(x)} "
                    "(logical values are not read as 0/1)")
    if isinstance(x, numbers.Real):
        return float(x)
    if isinstance(x, numbers.Complex):
        raise error(f"{where}: expected a real number, found the complex {x!r}")
    raise error(f"{where}: expected a real (numeric) entry, found {describe(x)}")


def numeric_matrix(value: Any, where: str, error: Type[InputFormatError] = InputFormatError,
                   max_magnitude: float = MAX_MAGNITUDE) -> np.ndarray:
    """A real float matrix from a scalar, a row list, a list of rows or a numeric array.

    An empty list is a 0x0 matrix and a flat list one row. Every row must have the same
    length, every entry be a finite real number (not a boolean) of magnitude at most
    ``max_magnitude``. Messages name ``where`` and the offending row or entry.
    """
    if isinstance(value, np.ndarray):
        kind = value.dtype.kind
        if kind == "b":
            raise error(f"{where}: expected a real matrix, found a logical (boolean) array; "
                        "convert it to double first")
        if kind == "c":
            raise error(f"{where}: expected real data, found complex entries")
        if kind == "O":
            value = value.tolist()
        elif kind not in "iuf" and value.size:
            raise error(f"{where}: expected a real matrix, found an array of type {value.dtype}")
        else:
            arr = value.astype(float)
            if arr.ndim > 2:
                raise error(f"{where}: expected a 2-D matrix, found {arr.ndim} dimensions "
                            f"{arr.shape}")
            if arr.ndim == 0:
                arr = arr.reshape(1, 1)
            elif arr.ndim == 1:
                arr = arr.reshape(1, -1) if arr.size else np.zeros((0, 0))
            return _finite(arr, where, error, max_magnitude)
    if isinstance(value, (list, tuple)):
        if not value:
            return np.zeros((0, 0))
        if all(not isinstance(r, (list, tuple)) for r in value):
            rows = [list(value)]
        elif all(isinstance(r, (list, tuple)) for r in value):
            rows = [list(r) for r in value]
            for i, r in enumerate(rows):
                if len(r) != len(rows[0]):
                    raise error(f"{where}: row {i} has {len(r)} entries, row 0 has "
                                f"{len(rows[0])}; every row of a matrix must have the same "
                                "length")
        else:
            raise error(f"{where}: expected a list of rows (lists of numbers) or one list of "
                        "numbers, found a mixture of lists and numbers")
        vals = []
        for i, r in enumerate(rows):
            for j, x in enumerate(r):
                vals.append(_number(x, f"{where}, entry [{i}][{j}]", error))
        arr = np.array(vals, dtype=float).reshape(len(rows), len(rows[0]))
        if len(rows[0]) == 0:
            arr = np.zeros((len(rows), 0))
        return _finite(arr, where, error, max_magnitude)
    return _finite(np.array([[_number(value, where, error)]]), where, error, max_magnitude)


def _finite(arr: np.ndarray, where: str, error: Type[InputFormatError],
            max_magnitude: float) -> np.ndarray:
    bad = ~np.isfinite(arr)
    if bad.any():
        i, j = (int(k) for k in np.argwhere(bad)[0])
        raise error(f"{where}: non-finite entry [{i}][{j}] = {float(arr[i, j])!r}; expected "
                    "finite numbers")
    big = np.abs(arr) > max_magnitude
    if big.any():
        i, j = (int(k) for k in np.argwhere(big)[0])
        raise error(f"{where}: entry [{i}][{j}] = {float(arr[i, j])!r} exceeds "
                    f"{max_magnitude:g} in "
                    "magnitude (products of the data must stay finite in float64); rescale "
                    "the model's units")
    return arr


def check_keys(obj: Any, where: str, required: Collection[str],
               optional: Collection[str] = (),
               error: Type[InputFormatError] = InputFormatError,
               allow_extra: Callable[[str], bool] | None = None) -> dict:
    """``obj`` must be a JSON object with all ``required`` members and no unknown one."""
    if not isinstance(obj, dict):
        raise error(f"{where}: expected a JSON object, found {describe(obj)}")
    missing = [k for k in required if k not in obj]
    if missing:
        raise error(f"{where}: missing member{'s' if len(missing) > 1 else ''} "
                    f"{', '.join(repr(k) for k in missing)}")
    known = set(required) | set(optional)
    extra = sorted(k for k in obj if k not in known and not (allow_extra and allow_extra(k)))
    if extra:
        raise error(f"{where}: unknown member{'s' if len(extra) > 1 else ''} "
                    f"{', '.join(repr(k) for k in extra)} (expected "
                    f"{', '.join(sorted(known))})")
    return obj

"""Reading and writing plants and controllers: JSON and MATLAB ``.mat`` files.

Plant formats (all readable from ``.json`` and ``.mat``):

1. HIFOO's plant structure: fields ``A, B1, B2, C1, C2, D11, D12, D21`` and optionally ``D22``
   (zero if absent). COMPleib's ``B``/``C`` spelling of ``B2``/``C2`` is accepted too.
2. A single ``A, B, C, D`` (as MATLAB's ``ssdata`` gives) with the partition sizes
   ``nw, nu, nz, ny`` as fields.
3. The package's own full form (what :func:`write_plant` writes): ``A, B, C, D`` plus
   ``inputs``, ``outputs``, ``groups`` (names of ``w, u, w_delta, z, y, z_delta``) and
   ``parameters``, *and* the HIFOO fields of the nominal plant (parameter channels at delta = 0),
   so that MATLAB/HIFOO users can read the same file.

Optional name fields ``w, u, z, y`` (lists of strings) name the channels, ``name`` and
``format`` identify the file, and free-form data go in a ``metadata`` object (kept in
:attr:`Plant.metadata`). Any other top-level field is refused with the list of the allowed ones
(:data:`PLANT_FIELDS`): a misspelt ``D22`` or ``C1`` must not be read as metadata while the
plant silently takes its default. The metadata fields earlier versions of :func:`write_plant`
wrote at the top level (``model``, ``variant``, ``segments``, ``ei_factor``, ``strategy``,
``payload_mass``, ``source``) are still read into the metadata. The partition sizes ``nw, nu,
nz, ny`` (and COMPleib's ``nx``) may accompany the HIFOO fields; they must then match them.

Sets of channel plants (what a robust certificate is about) are read and written by
:mod:`lmi_codesign.channel_plants`, in the full form above.

Controller format: HIFOO's ``a, b, c, d`` (a static gain may give ``d`` alone), optional
``inputs`` (measurement names) and ``outputs`` (control names); without names the controller maps
all measurements to all controls in order.

Loading never evaluates code: JSON via :func:`lmi_codesign.strictread.loads_json` (duplicate
keys, NaN/Infinity literals and excessive nesting refused), MAT files via
:func:`scipy.io.loadmat` with numeric arrays only (MATLAB objects are rejected with the ``save``
call that works). Matrices must be real, finite, non-boolean and rectangular, partition sizes
exact non-negative integers (:func:`lmi_codesign.strictread.numeric_matrix`,
:func:`~lmi_codesign.strictread.exact_int`); every error names the file and the field.

Discrete-time data are refused: a field ``Ts`` (also ``dt`` or ``sample_time``) other than 0
marks a discrete-time model (``-1``: discrete with an unspecified sampling period, MATLAB's
convention), and lmi_codesign handles continuous time only.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from . import strictread
from .errors import DimensionError, InputFormatError
from .plants import Plant, PlantParameter
from .systems import System

__all__ = [
    "PLANT_FORMAT",
    "PLANT_FIELDS",
    "CONTROLLER_FORMAT",
    "read_plant",
    "read_controller",
    "plant_from_dict",
    "controller_from_dict",
    "plant_to_dict",
    "controller_to_dict",
    "write_plant",
    "write_controller",
    "load_fields",
]

PLANT_FORMAT = "lmi_codesign.plant/1"
CONTROLLER_FORMAT = "lmi_codesign.controller/1"

#: Top-level fields a plant file may have: the matrices of the three formats, the partition
#: sizes, the signal names of the channels and of the full form, the sampling-time fields
#: (refused unless 0, see :func:`plant_from_dict`), and ``format``, ``name``, ``metadata``.
PLANT_FIELDS = frozenset({
    "A", "B1", "B2", "B", "C1", "C2", "C", "D11", "D12", "D21", "D22", "D",
    "nx", "nw", "nu", "nz", "ny", "w", "u", "z", "y",
    "inputs", "outputs", "states", "groups", "parameters",
    "Ts", "dt", "sample_time", "format", "name", "metadata"})
#: Metadata fields that :func:`write_plant` wrote at the top level before the ``metadata``
#: object existed (ELMO and COMPleib plants); still read, into :attr:`Plant.metadata`.
_OLD_METADATA_FIELDS = frozenset({"model", "variant", "segments", "ei_factor", "strategy",
                                  "payload_mass", "source"})

_MAT_ADVICE = (
    "scipy cannot read MATLAB ss/tf objects or classdef objects. In MATLAB, save numeric "
    "matrices instead, e.g. for a plant: [A,B,C,D] = ssdata(P); nw = ...; nu = ...; nz = ...; "
    "ny = ...; save('plant.mat','A','B','C','D','nw','nu','nz','ny') (or a HIFOO struct: "
    "save('plant.mat','-struct','P')), and for a controller: [a,b,c,d] = ssdata(K); "
    "save('controller.mat','a','b','c','d')")


def load_fields(path: str | Path, max_bytes: int | None = None) -> dict[str, Any]:
    """Read a ``.json`` or ``.mat`` file into a dict of fields (no code is evaluated).

    ``max_bytes``: refuse a larger file before reading it (None: any size).
    """
    path = Path(path)
    if not path.exists():
        raise InputFormatError(f"{path}: no such file")
    if max_bytes is not None and path.is_file() and path.stat().st_size > max_bytes:
        raise InputFormatError(f"{path}: the file has {path.stat().st_size} bytes, more than "
                               f"the {max_bytes} accepted here (lmi_codesign.sizes)")
    suffix = path.suffix.lower()
    if suffix == ".json":
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputFormatError(f"{path}: cannot read ({exc})") from exc
        data = strictread.loads_json(text, str(path))
        if not isinstance(data, dict):
            raise InputFormatError(f"{path}: expected a JSON object with matrix fields, found "
                                   f"{type(data).__name__}")
        return data
    if suffix == ".mat":
        return _load_mat(path)
    raise InputFormatError(f"{path}: expected a .json or .mat file, found suffix {suffix!r}")


def _load_mat(path: Path) -> dict[str, Any]:
    import scipy.io

    try:
        raw = scipy.io.loadmat(str(path), squeeze_me=False, struct_as_record=True,
                               chars_as_strings=True)
    except NotImplementedError as exc:  # v7.3 (HDF5) files
        raise InputFormatError(f"{path}: MATLAB v7.3 files are not supported; save with "
                               f"save(..., '-v7') ({exc})") from exc
    except Exception as exc:  # scipy raises several types for corrupt files
        raise InputFormatError(f"{path}: cannot read as a MAT file ({exc})") from exc
    fields = {k: v for k, v in raw.items() if not k.startswith("__")}
    for k, v in fields.items():
        # MatlabOpaque: classdef (MCOS) objects such as ss/tf; MatlabObject: old-style class
        # objects (loadmat returns them as structs, which must not be read as a plant)
        if type(v).__name__ in ("MatlabOpaque", "MatlabObject", "MatlabFunction") or (
                isinstance(v, np.ndarray)
                                                   and v.dtype == object
                                                   and v.dtype.names is None and v.size
                                                   and type(v.flat[0]).__name__ == "MatlabOpaque"):
            raise InputFormatError(f"{path}: variable {k!r} is a MATLAB object. {_MAT_ADVICE}")
    # a single struct variable holding the fields (save('f.mat','P') with P a struct)
    if len(fields) == 1:
        (only,) = fields.values()
        if isinstance(only, np.ndarray) and only.dtype.names:
            rec = only.reshape(-1)[0]
            fields = {name: rec[name] for name in only.dtype.names}
    out: dict[str, Any] = {}
    for k, v in fields.items():
        out[k] = _mat_value(v)
    return out


def _mat_value(v: Any) -> Any:
    if isinstance(v, np.ndarray):
        if v.dtype.kind in "US":
            return [str(x).strip() for x in v.reshape(-1)] if v.size > 1 else str(v.reshape(-1)[0]
                                                                                  if v.size else "")
        if v.dtype == object:
            items = [_mat_value(x) for x in v.reshape(-1)]
            return [i[0] if isinstance(i, list) and len(i) == 1 else i for i in items]
        if v.dtype.names:
            rec = v.reshape(-1)[0]
            return {name: _mat_value(rec[name]) for name in v.dtype.names}
        return v
    return v


def _matrix(fields: Mapping[str, Any], key: str, where: str) -> np.ndarray:
    return strictread.numeric_matrix(fields[key], f"{where}: field {key!r}")


def _names(fields: Mapping[str, Any], key: str, where: str = "") -> list[str] | None:
    val = fields.get(key)
    if val is None:
        return None
    if isinstance(val, str):
        return [val]
    if isinstance(val, np.ndarray):
        val = val.reshape(-1).tolist()
    if not isinstance(val, (list, tuple)) or not all(isinstance(v, str) for v in val):
        raise InputFormatError(f"{where or 'file'}: field {key!r} must be a list of signal "
                               f"names (strings), found {strictread.describe(val)}")
    return [str(v) for v in val]


def _size(fields: Mapping[str, Any], key: str, where: str) -> int:
    return strictread.exact_int(fields[key], f"{where}: field {key!r} (a partition size)")


def _check_continuous(fields: Mapping[str, Any], where: str) -> None:
    for key in ("Ts", "dt", "sample_time"):
        if key in fields:
            v = fields[key]
            try:
                ts = strictread.numeric_matrix(v, f"{where}: field {key!r}").reshape(-1)
            except InputFormatError:
                raise InputFormatError(f"{where}: field {key!r} (the sampling time) must be "
                                       f"a number, found {strictread.describe(v)}") from None
            if ts.size != 1:
                raise InputFormatError(f"{where}: field {key!r} (the sampling time) must be one "
                                       f"number, found {ts.size}")
            if ts[0] != 0:
                period = ("unspecified" if ts[0] == -1 else f"{ts[0]:g} s")
                raise InputFormatError(f"{where}: the data are a discrete-time model ({key} = "
                                       f"{ts[0]:g}, sampling period {period}); lmi_codesign "
                                       "handles continuous-time models only")


def _check_fields(fields: Mapping[str, Any], where: str) -> None:
    unknown = sorted(str(k) for k in set(fields) - PLANT_FIELDS - _OLD_METADATA_FIELDS)
    if unknown:
        raise InputFormatError(f"{where}: unknown field(s) {unknown} in a plant file; the "
                               f"fields of a plant are {sorted(PLANT_FIELDS)} (free-form data "
                               "go in a 'metadata' object)")


def _check_states(fields: Mapping[str, Any], where: str, max_states: int | None) -> None:
    """Refuse a plant over ``max_states`` states from the raw ``A`` (before converting it)."""
    if max_states is None or "A" not in fields:
        return
    a = fields["A"]
    n = a.shape[0] if isinstance(a, np.ndarray) and a.ndim else (
        len(a) if isinstance(a, (list, tuple)) else 0)
    if n > max_states:
        raise InputFormatError(f"{where}: the plant has {n} states (rows of 'A'), more than "
                               f"the {max_states} accepted here (lmi_codesign.sizes; reduce "
                               "the model first, e.g. fewer modes)")


def _metadata(fields: Mapping[str, Any], where: str) -> dict[str, Any]:
    meta = fields.get("metadata", {})
    if not isinstance(meta, Mapping):
        raise InputFormatError(f"{where}: field 'metadata' must be an object (a struct in a MAT "
                               f"file), found {strictread.describe(meta)}")
    out = {str(k): v for k, v in meta.items()}
    out.update({k: fields[k] for k in _OLD_METADATA_FIELDS if k in fields})
    # a MAT file returns every number as an array: one number back as a number
    return {k: (v.item() if isinstance(v, np.ndarray) and v.size == 1 and v.dtype.kind in "iuf"
                else v.tolist() if isinstance(v, np.ndarray) else v) for k, v in out.items()}


def _check_hifoo_sizes(fields: Mapping[str, Any], where: str, sizes: dict[str, int]) -> None:
    for k, n in sizes.items():
        if k in fields and _size(fields, k, where) != n:
            raise InputFormatError(f"{where}: field {k!r} = {_size(fields, k, where)} does not "
                                   f"match the HIFOO matrices, which give {k} = {n}")


def plant_from_dict(fields: Mapping[str, Any], name: str = "", where: str = "plant",
                    max_states: int | None = None) -> Plant:
    """Build a :class:`Plant` from a dict in one of the formats of this module.

    ``max_states``: refuse a plant with more states (read from the size of ``A`` before any
    conversion), None for any size. Unknown fields are refused (module docstring).
    """
    _check_continuous(fields, where)
    _check_fields(fields, where)
    _check_states(fields, where, max_states)
    keys = set(fields)
    meta = _metadata(fields, where)
    try:
        if "groups" in keys and {"A", "B", "C", "D", "inputs", "outputs"} <= keys:
            return _plant_full(fields, name, where, meta)
        if "A" in keys and ({"B1", "C1"} <= keys):
            B2 = "B2" if "B2" in keys else "B"
            C2 = "C2" if "C2" in keys else "C"
            need = ["A", "B1", B2, "C1", C2]
            missing = [k for k in need if k not in keys]
            if missing:
                raise InputFormatError(f"{where}: missing fields {missing} of the HIFOO plant "
                                       "structure (A, B1, B2, C1, C2, D11, D12, D21, [D22])")
            mats = {k: _matrix(fields, k, where) for k in need}
            opt = {}
            for k in ("D11", "D12", "D21", "D22"):
                opt[k] = _matrix(fields, k, where) if k in keys else None
            nw, nu = mats["B1"].shape[1], mats[B2].shape[1]
            nz, ny = mats["C1"].shape[0], mats[C2].shape[0]
            _check_hifoo_sizes(fields, where, {"nx": mats["A"].shape[0], "nw": nw, "nu": nu,
                                               "nz": nz, "ny": ny})
            if nu == 0 or ny == 0:
                raise InputFormatError(f"{where}: empty control or measurement channel "
                                       f"(nu = {nu}, ny = {ny}); expected at least one of each")
            for k, (r, c) in {"D11": (nz, nw), "D12": (nz, nu), "D21": (ny, nw),
                              "D22": (ny, nu)}.items():
                if opt[k] is not None and opt[k].size == 0 and r * c:
                    opt[k] = None
            plant = Plant.from_matrices(
                mats["A"], mats["B1"], mats[B2], mats["C1"], mats[C2], opt["D11"], opt["D12"],
                opt["D21"], opt["D22"], w=_names(fields, "w", where),
                u=_names(fields, "u", where), z=_names(fields, "z", where),
                y=_names(fields, "y", where), name=name, metadata=meta)
            return plant
        if {"A", "B", "C", "D"} <= keys:
            sizes = ["nw", "nu", "nz", "ny"]
            missing = [k for k in sizes if k not in keys]
            if missing:
                raise InputFormatError(f"{where}: a single A, B, C, D needs the partition sizes "
                                       f"nw, nu, nz, ny as fields; missing {missing}")
            A, B, C, D = (_matrix(fields, k, where) for k in "ABCD")
            nw, nu, nz, ny = (_size(fields, k, where) for k in sizes)
            if B.shape[1] != nw + nu or C.shape[0] != nz + ny:
                raise InputFormatError(f"{where}: partition sizes nw + nu = {nw + nu} and "
                                       f"nz + ny = {nz + ny} do not match B with {B.shape[1]} "
                                       f"columns and C with {C.shape[0]} rows")
            if D.shape != (nz + ny, nw + nu):
                raise InputFormatError(f"{where}: D has shape {D.shape}, expected "
                                       f"{(nz + ny, nw + nu)}")
            if nu == 0 or ny == 0:
                raise InputFormatError(f"{where}: empty control or measurement channel "
                                       f"(nu = {nu}, ny = {ny})")
            return Plant.from_matrices(
                A, B[:, :nw], B[:, nw:], C[:nz], C[nz:], D[:nz, :nw], D[:nz, nw:], D[nz:, :nw],
                D[nz:, nw:], w=_names(fields, "w", where), u=_names(fields, "u", where),
                z=_names(fields, "z", where), y=_names(fields, "y", where), name=name,
                metadata=meta)
    except DimensionError as exc:
        raise InputFormatError(f"{where}: {exc}") from exc
    raise InputFormatError(f"{where}: not a plant: expected the HIFOO fields A, B1, B2, C1, C2, "
                           f"D11, D12, D21, [D22], or A, B, C, D with nw, nu, nz, ny; found fields "
                           f"{sorted(keys)}")


def _plant_full(fields: Mapping[str, Any], name: str, where: str,
                meta: dict[str, Any]) -> Plant:
    A, B, C, D = (_matrix(fields, k, where) for k in "ABCD")
    groups = fields["groups"]
    if not isinstance(groups, Mapping):
        raise InputFormatError(f"{where}: field 'groups' must map group names to signal lists")
    system = System(A, B, C, D, _names(fields, "inputs", where),
                    _names(fields, "outputs", where), _names(fields, "states", where),
                    name or str(fields.get("name", "")))
    params = []
    for p in fields.get("parameters", []) or []:
        try:
            params.append(PlantParameter(str(p["name"]), float(p["nominal"]), float(p["scale"]),
                                         tuple(p["inputs"]), tuple(p["outputs"]),
                                         str(p.get("unit", ""))))
        except (KeyError, TypeError, ValueError) as exc:
            raise InputFormatError(f"{where}: malformed parameter entry "
                                   f"{strictread.describe(p)} ({exc})") from exc
    g = {k: tuple(_names(groups, k, f"{where}: groups") or ())
         for k in ("w", "u", "z", "y", "w_delta", "z_delta")}
    return Plant(system, g["w"], g["u"], g["z"], g["y"], g["w_delta"], g["z_delta"],
                 tuple(params), meta)


def controller_from_dict(fields: Mapping[str, Any], plant: Plant | None = None, name: str = "K",
                         where: str = "controller") -> System:
    """Build a controller :class:`System` from HIFOO's ``a, b, c, d`` fields.

    Without ``inputs``/``outputs`` names, the controller reads all of ``plant.y`` and drives all
    of ``plant.u`` (in order); the sizes must then match the plant's.
    """
    _check_continuous(fields, where)
    f = {k.lower() if k in ("A", "B", "C", "D") and k.lower() not in fields else k: v
         for k, v in fields.items()}
    if "d" not in f:
        raise InputFormatError(f"{where}: missing field 'd' of the HIFOO controller structure "
                               f"(a, b, c, d; a static gain may give d alone); found fields "
                               f"{sorted(fields)}")
    d = _matrix(f, "d", where)
    a = _matrix(f, "a", where) if "a" in f and np.size(f["a"]) else np.zeros((0, 0))
    nk = a.shape[0]
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise InputFormatError(f"{where}: 'a' must be square, found shape {a.shape}")
    if nk and ("b" not in f or "c" not in f):
        raise InputFormatError(f"{where}: 'a' has {nk} states but 'b' or 'c' is missing")
    b = _matrix(f, "b", where) if nk else np.zeros((0, d.shape[1]))
    c = _matrix(f, "c", where) if nk else np.zeros((d.shape[0], 0))
    ins = _names(fields, "inputs", where)
    outs = _names(fields, "outputs", where)
    if plant is not None:
        if ins is None:
            if d.shape[1] != len(plant.y):
                raise InputFormatError(
                    f"{where}: d has {d.shape[1]} columns but the plant has ny = {len(plant.y)} "
                    f"measurements {list(plant.y)}; give 'inputs' names to read a subset")
            ins = list(plant.y)
        if outs is None:
            if d.shape[0] != len(plant.u):
                raise InputFormatError(
                    f"{where}: d has {d.shape[0]} rows but the plant has nu = {len(plant.u)} "
                    f"controls {list(plant.u)}; give 'outputs' names to drive a subset")
            outs = list(plant.u)
    try:
        return System(a, b, c, d, ins, outs, None, name)
    except DimensionError as exc:
        raise InputFormatError(f"{where}: {exc}") from exc


def read_plant(path: str | Path, max_states: int | None = None,
               max_bytes: int | None = None) -> Plant:
    """Read a plant from a ``.json`` or ``.mat`` file (formats: module docstring).

    ``max_states`` and ``max_bytes`` refuse a larger plant or file before its matrices are
    converted (None: any size; the command-line program passes the bounds of
    :mod:`lmi_codesign.sizes`).
    """
    path = Path(path)
    fields = load_fields(path, max_bytes)
    return plant_from_dict(fields, name=str(fields.get("name", path.stem)), where=str(path),
                           max_states=max_states)


def read_controller(path: str | Path, plant: Plant | None = None,
                    max_states: int | None = None, max_bytes: int | None = None) -> System:
    """Read a controller from a ``.json`` or ``.mat`` file (HIFOO ``a, b, c, d``).

    ``max_states`` and ``max_bytes``: as for :func:`read_plant` (states: the rows of ``a``).
    """
    path = Path(path)
    fields = load_fields(path, max_bytes)
    a = fields.get("a", fields.get("A"))
    n = np.shape(a)[0] if isinstance(a, np.ndarray) and np.ndim(a) else (
        len(a) if isinstance(a, (list, tuple)) else 0)
    if max_states is not None and n > max_states:
        raise InputFormatError(f"{path}: the controller has {n} states (rows of 'a'), more "
                               f"than the {max_states} accepted here (lmi_codesign.sizes)")
    return controller_from_dict(fields, plant, name=str(fields.get("name", "K")), where=str(path))


def _tolist(a: np.ndarray) -> list:
    return np.asarray(a, dtype=float).tolist()


def plant_to_dict(plant: Plant) -> dict[str, Any]:
    """The plant as a JSON-ready dict: HIFOO fields (nominal) plus the full named form."""
    nominal = plant.with_parameters() if plant.parameters else plant
    s = plant.system
    out: dict[str, Any] = {
        "format": PLANT_FORMAT,
        "name": plant.name,
        "A": _tolist(nominal.A), "B1": _tolist(nominal.B1), "B2": _tolist(nominal.B2),
        "C1": _tolist(nominal.C1), "C2": _tolist(nominal.C2), "D11": _tolist(nominal.D11),
        "D12": _tolist(nominal.D12), "D21": _tolist(nominal.D21), "D22": _tolist(nominal.D22),
        "w": list(plant.w), "u": list(plant.u), "z": list(plant.z), "y": list(plant.y),
    }
    if plant.parameters:
        out.update({
            "B": _tolist(s.B), "C": _tolist(s.C), "D": _tolist(s.D),
            "inputs": list(s.inputs), "outputs": list(s.outputs), "states": list(s.states),
            "groups": {g: list(getattr(plant, g)) for g in ("w", "u", "z", "y", "w_delta",
                                                             "z_delta")},
            "parameters": [{"name": p.name, "nominal": p.nominal, "scale": p.scale,
                            "inputs": list(p.inputs), "outputs": list(p.outputs), "unit": p.unit}
                           for p in plant.parameters],
        })
    meta = {str(k): v for k, v in plant.metadata.items() if _jsonable(v)}
    if meta:
        out["metadata"] = meta
    return out


def _jsonable(v: Any) -> bool:
    try:
        json.dumps(v)
        return True
    except (TypeError, ValueError):
        return False


def controller_to_dict(controller: System) -> dict[str, Any]:
    """The controller as HIFOO fields ``a, b, c, d`` plus its signal names."""
    return {"format": CONTROLLER_FORMAT, "name": controller.name, "a": _tolist(controller.A),
            "b": _tolist(controller.B), "c": _tolist(controller.C), "d": _tolist(controller.D),
            "inputs": list(controller.inputs), "outputs": list(controller.outputs)}


def _write(data: dict[str, Any], path: Path) -> None:
    suffix = path.suffix.lower()
    if suffix == ".json":
        path.write_text(json.dumps(data, indent=1))
    elif suffix == ".mat":
        import scipy.io

        mat = {}
        for k, v in data.items():
            if isinstance(v, dict):
                mat[k] = {kk: (np.asarray(vv, dtype=object) if isinstance(vv, list) and vv
                               and isinstance(vv[0], str) else vv) for kk, vv in v.items()}
            elif isinstance(v, list) and v and isinstance(v[0], str):
                mat[k] = np.asarray(v, dtype=object)
            elif isinstance(v, list) and v and isinstance(v[0], dict):
                continue  # list of records: JSON only
            elif isinstance(v, list):
                arr = np.asarray(v, dtype=float)
                mat[k] = arr if arr.ndim == 2 else arr.reshape(0, 0) if arr.size == 0 else arr
            elif v is None:
                continue
            else:
                mat[k] = v
        scipy.io.savemat(str(path), mat, oned_as="column")
    else:
        raise InputFormatError(f"{path}: expected a .json or .mat output file, found suffix "
                               f"{suffix!r}")


def write_plant(plant: Plant, path: str | Path) -> None:
    """Write a plant as ``.json`` or ``.mat`` (readable back by :func:`read_plant`, and by MATLAB
    as HIFOO fields)."""
    path = Path(path)
    data = plant_to_dict(plant)
    if path.suffix.lower() == ".mat":
        data.pop("groups", None)
        data.pop("parameters", None)
        # MATLAB users get the nominal HIFOO plant; the full LFR stays in the JSON form.
        for k in ("B", "C", "D", "inputs", "outputs", "states"):
            data.pop(k, None)
    _write(data, path)


def write_controller(controller: System, path: str | Path) -> None:
    """Write a controller as ``.json`` or ``.mat`` with HIFOO fields ``a, b, c, d``."""
    _write(controller_to_dict(controller), Path(path))

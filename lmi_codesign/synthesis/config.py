"""Tuning configurations from TOML or JSON files (``lmi-codesign tune --structure FILE``).

A file lists the tunable blocks, the requirements (optional: the default is one H-infinity
bound on all ``w -> z`` of the plant) and the plant parameters held fixed (optional)::

    [[blocks]]
    type = "pid"                 # static | pi | pd | pid | ss | parameter
    name = "hub"
    input = "theta"              # or inputs = [...]
    output = "T"                 # or outputs = [...]
    tau = 0.2                    # pd/pid: derivative filter time constant
    tune_tau = false
    bounds = { kp = [-100.0, 0.0] }   # or [lower, upper] for every parameter
    initial = { kp = -1.0 }
    scale = { kp = 10.0 }        # random-start scales

    [[blocks]]
    type = "parameter"
    parameter = "payload_mass"   # a plant parameter (LFR channel), delta in [-1, 1]

    [[requirements]]
    type = "sotas"               # hinf | sotas | transport | parameter_max | rolloff
    name = "hub"
    acceleration = ["theta_ddot"]
    velocity = ["theta_dot"]
    position = ["theta"]
    disturbance = ["a_dist"]
    bandwidth_hz = 0.173         # or omega (rad/s)
    xi = 0.7

    [[requirements]]
    type = "transport"           # the template "hub" carried to another point (phi_GP)
    of = "hub"
    name = "tip"
    phi = [[12.18]]
    acceleration = ["tip_acc"]
    velocity = ["tip_vel"]
    position = ["tip_pos"]

    [[requirements]]
    type = "hinf"
    inputs = ["w[0]"]
    outputs = ["z[0]"]
    bound = 2.0
    output_weight = { num = [1.0, 0.5], den = [1.0, 50.0] }

    [fixed_parameters]
    payload_mass = 62.0

Weights: a number, a list (diagonal gains), ``{num, den}`` (a SISO transfer function),
``{A, B, C, D}`` (a state space) or ``{highpass = {crossover, low_gain, high_gain, order}}``.
Unknown keys are errors (a typo must not be silently ignored).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .. import strictread
from ..errors import InputFormatError, StructureError
from ..sizes import MAX_WEIGHT_ORDER
from ..requirements import (ControllerRollOff, HinfBound, ParameterMaximization, Requirement,
                            SotasTemplate, highpass_weight)
from ..plants import Plant
from ..systems import System
from ..tunable import (PD, PI, PID, ControllerStructure, PlantParameterBlock, StateSpaceBlock,
                       StaticGain)

__all__ = ["TuningConfig", "load_config", "config_from_dict", "default_structure"]


@dataclass(frozen=True, eq=False)
class TuningConfig:
    """Blocks, requirements and fixed plant parameters read from a file."""

    structure: ControllerStructure
    requirements: tuple[Requirement, ...] | None
    fixed_parameters: Mapping[str, float] = field(default_factory=dict)


def default_structure(plant: Plant, order: int = 0) -> ControllerStructure:
    """A full static gain (``order = 0``) or a full state-space controller of ``order`` states
    from every measurement to every control."""
    if order == 0:
        return ControllerStructure([StaticGain("K", plant.y, plant.u)])
    return ControllerStructure([StateSpaceBlock("K", plant.y, plant.u, order=order)])


def load_config(path: str | Path, plant: Plant) -> TuningConfig:
    """Read a ``.toml`` or ``.json`` tuning configuration (format: module docstring)."""
    path = Path(path)
    if not path.exists():
        raise InputFormatError(f"{path}: no such file")
    text = path.read_text()
    suffix = path.suffix.lower()
    try:
        if suffix == ".toml":
            import tomllib

            data = tomllib.loads(text)
        elif suffix == ".json":
            data = json.loads(text)
        else:
            raise InputFormatError(f"{path}: expected a .toml or .json structure file, found "
                                   f"suffix {suffix!r}")
    except (ValueError, UnicodeDecodeError) as exc:
        raise InputFormatError(f"{path}: cannot parse ({exc})") from exc
    return config_from_dict(data, plant, where=str(path))


def _take(d: Mapping[str, Any], allowed: set[str], where: str) -> dict[str, Any]:
    if not isinstance(d, Mapping):
        raise InputFormatError(f"{where}: expected a table/object, found {type(d).__name__}")
    unknown = sorted(set(d) - allowed)
    if unknown:
        raise InputFormatError(f"{where}: unknown keys {unknown}; allowed: {sorted(allowed)}")
    return dict(d)


def _signals(d: dict, one: str, many: str, where: str) -> tuple[str, ...]:
    if one in d and many in d:
        raise InputFormatError(f"{where}: give either {one!r} or {many!r}, not both")
    if one in d:
        return (str(d.pop(one)),)
    if many in d:
        v = d.pop(many)
        return (v,) if isinstance(v, str) else tuple(str(x) for x in v)
    raise InputFormatError(f"{where}: missing {one!r} (or {many!r})")


def _weight(spec: Any, where: str) -> Any:
    if spec is None or isinstance(spec, (int, float)):
        return spec
    if isinstance(spec, list):
        return np.asarray(spec, dtype=float)
    if isinstance(spec, Mapping):
        keys = set(spec)
        if keys == {"num", "den"}:
            import control

            try:
                return System.from_control(control.tf(list(spec["num"]), list(spec["den"])))
            except Exception as exc:   # control raises several types for bad polynomials
                raise InputFormatError(f"{where}: bad transfer function {dict(spec)} ({exc})")
        if keys <= {"A", "B", "C", "D"} and "D" in keys:
            return System(spec.get("A", []), spec.get("B", []), spec.get("C", []), spec["D"])
        if keys == {"highpass"}:
            hp = _take(spec["highpass"], {"crossover", "low_gain", "high_gain", "order"},
                       f"{where}.highpass")
            if "order" in hp:
                hp["order"] = strictread.exact_int(hp["order"], f"{where}.highpass.order", 1,
                                                   MAX_WEIGHT_ORDER)
            return highpass_weight(float(hp.pop("crossover")), **hp)
    raise InputFormatError(f"{where}: a weight must be a number, a list of gains, {{num, den}}, "
                           f"{{A, B, C, D}} or {{highpass = {{...}}}}; found {spec!r}")


_COMMON = {"type", "name", "input", "inputs", "output", "outputs", "bounds", "initial", "scale"}


def _block(d: Mapping[str, Any], plant: Plant, where: str):
    kind = str(d.get("type", "")).lower()
    if kind == "parameter":
        b = _take(d, {"type", "name", "parameter", "bounds", "initial", "scale"}, where)
        if "parameter" not in b:
            raise InputFormatError(f"{where}: a parameter block needs 'parameter' (one of "
                                   f"{[p.name for p in plant.parameters]})")
        try:
            par = plant.parameter(str(b["parameter"]))
        except Exception as exc:
            raise StructureError(f"{where}: {exc}") from exc
        kw = {k: b[k] for k in ("bounds", "initial", "scale") if k in b}
        return PlantParameterBlock(par, name=str(b.get("name", par.name)), **kw)
    extra = {"static": {"mask", "fixed"}, "pi": set(), "pd": {"tau", "tune_tau", "tau_bounds"},
             "pid": {"tau", "tune_tau", "tau_bounds"}, "ss": {"order", "strictly_proper"}}
    if kind not in extra:
        raise InputFormatError(f"{where}: unknown block type {kind!r}; expected one of "
                               f"{sorted(extra) + ['parameter']}")
    b = _take(d, _COMMON | extra[kind], where)
    if "name" not in b:
        raise InputFormatError(f"{where}: missing 'name'")
    name = str(b.pop("name"))
    b.pop("type")
    ins = _signals(b, "input", "inputs", where)
    outs = _signals(b, "output", "outputs", where)
    bounds = b.pop("bounds", None)
    if isinstance(bounds, list):
        bounds = tuple(bounds)
    common = {"bounds": bounds, "initial_values": b.pop("initial", None),
              "scale": b.pop("scale", None)}
    if kind == "static":
        return StaticGain(name, ins, outs, mask=b.get("mask"), fixed=b.get("fixed"), **common)
    if kind == "ss":
        # at most the plant's states: a full-order H-infinity controller needs no more
        order = strictread.exact_int(b.get("order", 1), f"{where}: 'order' (a controller "
                                     f"order, at most the plant's {plant.n_states} states)", 0,
                                     max(plant.n_states, 1))
        return StateSpaceBlock(name, ins, outs, order=order,
                               strictly_proper=bool(b.get("strictly_proper", False)), **common)
    cls = {"pi": PI, "pd": PD, "pid": PID}[kind]
    kw = {k: b[k] for k in ("tau", "tune_tau", "tau_bounds") if k in b}
    return cls(name, ins, outs, **kw, **common)


def _requirement(d: Mapping[str, Any], done: dict[str, Requirement], where: str) -> Requirement:
    kind = str(d.get("type", "")).lower()
    if kind == "hinf":
        r = _take(d, {"type", "name", "inputs", "outputs", "bound", "input_weight",
                      "output_weight"}, where)
        return HinfBound(_signals(r, "input", "inputs", where),
                         _signals(r, "output", "outputs", where), float(r.get("bound", 1.0)),
                         _weight(r.get("input_weight"), f"{where}.input_weight"),
                         _weight(r.get("output_weight"), f"{where}.output_weight"),
                         str(r.get("name", "hinf")))
    if kind == "sotas":
        r = _take(d, {"type", "name", "acceleration", "velocity", "position", "disturbance",
                      "omega", "bandwidth_hz", "xi", "output_map", "disturbance_gain", "bound",
                      "check_kinematics"}, where)
        if ("omega" in r) == ("bandwidth_hz" in r):
            raise InputFormatError(f"{where}: give exactly one of 'omega' (rad/s) and "
                                   "'bandwidth_hz'")
        omega = r["omega"] if "omega" in r else 2 * np.pi * np.asarray(r["bandwidth_hz"], float)
        try:
            return SotasTemplate(r["acceleration"], r["velocity"], r["position"],
                                 r["disturbance"], omega, r.get("xi", 0.7), r.get("output_map"),
                                 r.get("disturbance_gain", "auto"), None,
                                 float(r.get("bound", 1.0)),
                                 bool(r.get("check_kinematics", True)),
                                 str(r.get("name", "sotas")))
        except KeyError as exc:
            raise InputFormatError(f"{where}: missing {exc.args[0]!r}") from exc
    if kind == "transport":
        r = _take(d, {"type", "name", "of", "phi", "acceleration", "velocity", "position"},
                  where)
        base = done.get(str(r.get("of")))
        if not isinstance(base, SotasTemplate):
            raise InputFormatError(f"{where}: 'of' must name an earlier sotas requirement; "
                                   f"found {r.get('of')!r} (earlier: {sorted(done)})")
        try:
            return base.transported_to(r["phi"], r["acceleration"], r["velocity"],
                                       r["position"], name=r.get("name"))
        except KeyError as exc:
            raise InputFormatError(f"{where}: missing {exc.args[0]!r}") from exc
    if kind == "parameter_max":
        r = _take(d, {"type", "name", "parameter", "weight", "maximize"}, where)
        if "parameter" not in r:
            raise InputFormatError(f"{where}: missing 'parameter'")
        return ParameterMaximization(str(r["parameter"]), float(r.get("weight", 1.0)),
                                     bool(r.get("maximize", True)), str(r.get("name", "")))
    if kind == "rolloff":
        r = _take(d, {"type", "name", "weight", "inputs", "outputs", "closed_loop", "bound"},
                  where)
        if "weight" not in r:
            raise InputFormatError(f"{where}: missing 'weight'")
        ins = tuple(r["inputs"]) if "inputs" in r else None
        outs = tuple(r["outputs"]) if "outputs" in r else None
        return ControllerRollOff(_weight(r["weight"], f"{where}.weight"), ins, outs,
                                 bool(r.get("closed_loop", True)), float(r.get("bound", 1.0)),
                                 str(r.get("name", "rolloff")))
    raise InputFormatError(f"{where}: unknown requirement type {kind!r}; expected one of "
                           "['hinf', 'sotas', 'transport', 'parameter_max', 'rolloff']")


def config_from_dict(data: Mapping[str, Any], plant: Plant, where: str = "structure"
                     ) -> TuningConfig:
    """Build a :class:`TuningConfig` from parsed data (format: module docstring)."""
    top = _take(data, {"blocks", "requirements", "fixed_parameters"}, where)
    blocks_spec = top.get("blocks")
    if not isinstance(blocks_spec, list) or not blocks_spec:
        raise InputFormatError(f"{where}: expected a non-empty list 'blocks'")
    blocks = [_block(b, plant, f"{where}: blocks[{i}]") for i, b in enumerate(blocks_spec)]
    reqs = None
    if "requirements" in top:
        if not isinstance(top["requirements"], list):
            raise InputFormatError(f"{where}: 'requirements' must be a list")
        done: dict[str, Requirement] = {}
        reqs = []
        for i, r in enumerate(top["requirements"]):
            req = _requirement(r, done, f"{where}: requirements[{i}]")
            done[req.name] = req
            reqs.append(req)
        reqs = tuple(reqs)
    fixed = top.get("fixed_parameters", {}) or {}
    if not isinstance(fixed, Mapping):
        raise InputFormatError(f"{where}: 'fixed_parameters' must be a table of values")
    return TuningConfig(ControllerStructure(blocks), reqs,
                        {str(k): float(v) for k, v in fixed.items()})

"""Certificates for a plant and a controller: the exact closed loop, its bounds, the JSON file.

:func:`certify` builds the closed loop ``F_l(P, K)`` *exactly* (rational arithmetic from the
float64 data of the plant and the controller, :func:`lmi_codesign.certify.exact.closed_loop_exact`),
certifies it with :func:`lmi_codesign.certify.bounds.certify_exact`, and returns a
:class:`Certificate` that writes the JSON format of :mod:`lmi_codesign.certify.format`.
:func:`system_certificate` does the same for a closed loop given directly as a
:class:`~lmi_codesign.systems.System` (its float data taken as exact; no plant/controller in the
file). Only a certified result can be written: a certificate is never issued for a claim that
was not proven.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import platform
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import numpy as np

from ..errors import CertificationError
from ..plants import Plant
from ..systems import System
from . import exact
from . import format as fmt
from .bounds import CertifyOptions, GammaBound, certify_exact
from .tolerances import CERTIFY_RTOL
from .verify_data import plant_digest

__all__ = ["Certificate", "certify", "system_certificate", "encode_plant", "INEQUALITY"]

#: Text of the verified inequality, stored in every certificate (defined with the format).
INEQUALITY = fmt.BRL_INEQUALITY


@dataclass(frozen=True, eq=False)
class Certificate:
    """A certification result with everything needed to write and re-check the certificate.

    Attributes
    ----------
    bound : GammaBound
        The proven bounds (and the verified ``P``).
    closed_loop : tuple of fmpq_mat
        The exact closed loop ``(A, B, C, D)``.
    inputs, outputs : tuple of str
        Closed-loop signal names (``w`` and ``z``).
    plant : dict or None
        Float plant blocks ``A, B1, B2, C1, C2, D11, D12, D21, D22`` and names ``w, u, z, y``.
    controller : dict or None
        Float controller blocks ``a, b, c, d`` and names ``inputs, outputs``.
    name : str
    metadata : dict
    """

    bound: GammaBound
    closed_loop: tuple
    inputs: tuple[str, ...]
    outputs: tuple[str, ...]
    plant: dict | None = None
    controller: dict | None = None
    name: str = ""
    metadata: dict = field(default_factory=dict)

    # convenient pass-through of the claims
    certified = property(lambda self: self.bound.certified)
    stable = property(lambda self: self.bound.stable)
    gamma_lo = property(lambda self: self.bound.gamma_lo)
    gamma_hi = property(lambda self: self.bound.gamma_hi)
    peak_frequency = property(lambda self: self.bound.peak_frequency)

    def to_dict(self) -> dict[str, Any]:
        """The sealed certificate document (raises :class:`CertificationError` if not certified)."""
        b = self.bound
        if not b.certified or b.gamma_hi is None or b.gamma_lo is None or not b.P_terms:
            raise CertificationError(f"{self.name or 'closed loop'}: not certified ({b.reason});"
                                     " no certificate can be written")
        A, B, C, D = self.closed_loop
        v = np.asarray(b.lower_vector, dtype=complex)
        doc: dict[str, Any] = {
            "format": fmt.FORMAT,
            "name": self.name,
            "claims": {
                "certified": True, "stable": True,
                "gamma_lo": fmt.encode_float(b.gamma_lo), "gamma_hi": fmt.encode_float(b.gamma_hi),
                "peak_frequency": fmt.encode_float(b.peak_frequency),
                "gamma_lo_decimal": fmt.decimal(b.gamma_lo),
                "gamma_hi_decimal": fmt.decimal(b.gamma_hi),
            },
            "plant": encode_plant(self.plant) if self.plant is not None else None,
            "controller": (_encode_controller(self.controller) if self.controller is not None
                           else None),
            "closed_loop": {"A": fmt.encode_rational_matrix(A), "B": fmt.encode_rational_matrix(B),
                            "C": fmt.encode_rational_matrix(C), "D": fmt.encode_rational_matrix(D),
                            "inputs": list(self.inputs), "outputs": list(self.outputs)},
            "upper_bound": {"gamma": fmt.encode_float(b.gamma_hi),
                            "P_terms": [fmt.encode_matrix(t) for t in b.P_terms],
                            "inequality": INEQUALITY, "method": b.method},
            "lower_bound": {"gamma": fmt.encode_float(b.gamma_lo),
                            "omega": fmt.encode_float(b.peak_frequency),
                            "v_real": fmt.encode_vector(v.real),
                            "v_imag": fmt.encode_vector(v.imag),
                            "statement": fmt.LOWER_STATEMENT},
            "metadata": dict(self.metadata),
        }
        if self.plant is not None:   # the identity of the plant the claims are about
            doc["claims"]["plant_digest"] = plant_digest(self.plant)
        if b.congruence is not None:
            doc["upper_bound"]["congruence"] = fmt.encode_matrix(b.congruence)
        return fmt.seal(doc)

    def to_json(self, indent: int | None = 1) -> str:
        """The certificate as JSON text."""
        return json.dumps(self.to_dict(), indent=indent, allow_nan=False)

    def write(self, path: str | Path) -> Path:
        """Write the certificate file; returns its path."""
        path = Path(path)
        path.write_text(self.to_json() + "\n", encoding="utf-8")
        return path


def encode_plant(p: dict) -> dict[str, Any]:
    """The ``plant`` member of a certificate: the nine blocks in exact (hex) encoding, the
    signal names and the name (read back by :func:`.verify_data.plant_data`)."""
    out: dict[str, Any] = {k: fmt.encode_matrix(p[k]) for k in
                           ("A", "B1", "B2", "C1", "C2", "D11", "D12", "D21", "D22")}
    out.update({k: list(p[k]) for k in ("w", "u", "z", "y")})
    out["name"] = str(p.get("name", ""))
    return out


def _encode_controller(k: dict) -> dict[str, Any]:
    out: dict[str, Any] = {x: fmt.encode_matrix(k[x]) for x in ("a", "b", "c", "d")}
    out.update({"inputs": list(k["inputs"]), "outputs": list(k["outputs"]),
                "name": str(k.get("name", ""))})
    return out


def plant_blocks(plant: Plant) -> dict[str, Any]:
    """The HIFOO blocks and channel names of a plant (parameter channels excluded)."""
    return {"A": np.array(plant.A), "B1": np.array(plant.B1), "B2": np.array(plant.B2),
            "C1": np.array(plant.C1), "C2": np.array(plant.C2), "D11": np.array(plant.D11),
            "D12": np.array(plant.D12), "D21": np.array(plant.D21), "D22": np.array(plant.D22),
            "w": tuple(plant.w), "u": tuple(plant.u), "z": tuple(plant.z), "y": tuple(plant.y),
            "name": plant.name}


def controller_blocks(controller: System) -> dict[str, Any]:
    """The blocks ``a, b, c, d`` and signal names of a controller."""
    return {"a": np.array(controller.A), "b": np.array(controller.B),
            "c": np.array(controller.C), "d": np.array(controller.D),
            "inputs": tuple(controller.inputs), "outputs": tuple(controller.outputs),
            "name": controller.name}


def _metadata(bound: GammaBound, opts: CertifyOptions) -> dict[str, Any]:
    import flint
    import scipy

    from .. import __version__

    return {
        "created": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "software": {"lmi_codesign": __version__, "python": platform.python_version(),
                     "numpy": np.__version__, "scipy": scipy.__version__,
                     "python-flint": flint.__version__},
        "method": bound.method,
        "data": "float64 data of the plant and controller taken as exact rationals",
        "time_s": f"{bound.time_s:.6f}",
        "target_rtol": repr(opts.target_rtol),
        "tightness": repr(bound.tightness) if bound.tightness is not None else None,
        "inflation_over_estimate": repr(bound.inflation) if bound.inflation is not None else None,
        "gamma_estimate": repr(bound.gamma_hat) if math.isfinite(bound.gamma_hat) else None,
        "candidates_checked": bound.attempts,
        "ball_precision_bits": bound.prec,
        "stability_proof": bound.stability_proof,
    }


def certify(plant: Plant, controller: System, *, target_rtol: float = CERTIFY_RTOL,
            time_limit: float | None = None, options: CertifyOptions | None = None,
            progress: Callable[[str], None] | None = None) -> Certificate:
    """Certify the closed loop of ``plant`` and ``controller`` (built exactly).

    Parameters
    ----------
    plant : Plant
        The plant (its ``w -> z`` channel, parameter channels at ``delta = 0``).
    controller : System
        Inputs among ``plant.y``, outputs among ``plant.u`` (by name).
    target_rtol, time_limit, options, progress
        As in :func:`lmi_codesign.certify.bounds.certify_system`.

    Returns
    -------
    Certificate
        ``Certificate.certified`` tells whether the upper bound was proven; only then can it be
        written.
    """
    opts = options or CertifyOptions(target_rtol=target_rtol, time_limit=time_limit)
    # validates the signal names the same way the float closed loop does
    float_cl = plant.closed_loop(controller)
    pb, kb = plant_blocks(plant), controller_blocks(controller)
    K = exact.expand_controller(kb["a"], kb["b"], kb["c"], kb["d"], kb["inputs"], kb["outputs"],
                                pb["y"], pb["u"])
    try:
        data = exact.closed_loop_exact(pb, K)
    except ZeroDivisionError as exc:
        raise CertificationError(f"{plant.name}: the loop with {controller.name!r} is not well "
                                 "posed (I - DK D22 is singular)") from exc
    approx = System(*(exact.fmpq_to_float(M) for M in data), float_cl.inputs, float_cl.outputs,
                    float_cl.states, float_cl.name)
    bound = certify_exact(data, approx, opts, progress=progress)
    return Certificate(bound, data, tuple(approx.inputs), tuple(approx.outputs), pb, kb,
                       approx.name, _metadata(bound, opts))


def system_certificate(cl: System, *, target_rtol: float = CERTIFY_RTOL,
                       time_limit: float | None = None, options: CertifyOptions | None = None,
                       progress: Callable[[str], None] | None = None) -> Certificate:
    """Certify a closed loop given directly (float data taken as exact; no plant in the file)."""
    opts = options or CertifyOptions(target_rtol=target_rtol, time_limit=time_limit)
    data = tuple(exact.fmpq_matrix(M) for M in (cl.A, cl.B, cl.C, cl.D))
    bound = certify_exact(data, cl, opts, progress=progress)
    return Certificate(bound, data, tuple(cl.inputs), tuple(cl.outputs), None, None, cl.name,
                       _metadata(bound, opts))

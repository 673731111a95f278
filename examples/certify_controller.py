"""Certify a controller, write the certificate, re-verify it independently.

Run: ``python examples/certify_controller.py [--out DIR]`` (about a second).

1. Loads COMPleib AC15 and the static output-feedback gain shipped with the package (the same
   pair as ``lmi-codesign certify --example``), or builds them from matrices.
2. :func:`lmi_codesign.certify.certify` closes the loop *exactly* (rational arithmetic on the
   float64 data) and proves ``gamma_lo <= ||T_wz||_inf <= gamma_hi`` and stability.
3. Writes the JSON certificate and re-checks it with the independent verifier
   :func:`lmi_codesign.certify.verify.verify_file`, once on its own and once against the
   user's own plant and controller (bit-for-bit equality of the data).
4. Edits one digit of the certificate and shows that the verifier rejects it.
"""

from __future__ import annotations

import argparse
import json
import tempfile
from importlib import resources
from pathlib import Path

from lmi_codesign import compleib
from lmi_codesign.certify import certify, summary
from lmi_codesign.certify.certificate import controller_blocks, plant_blocks
from lmi_codesign.certify.verify import verify_file
from lmi_codesign.io import controller_from_dict


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="folder for the certificate (default: temp)")
    ap.add_argument("--quick", action="store_true", help="accepted for uniformity (fast anyway)")
    args = ap.parse_args()
    out = Path(args.out or tempfile.mkdtemp(prefix="lmi_codesign_"))
    out.mkdir(parents=True, exist_ok=True)

    plant = compleib.load("AC15")
    data = json.loads(resources.files("lmi_codesign.data")
                      .joinpath("ac15_example_controller.json").read_text())
    K = controller_from_dict(data, plant, name="K_AC15")
    print(f"plant {plant.name}: {plant.n_states} states, {len(plant.w)} w, {len(plant.u)} u, "
          f"{len(plant.z)} z, {len(plant.y)} y; controller {K.n_states} states "
          f"(static gain {K.D.shape[0]}x{K.D.shape[1]})")

    cert = certify(plant, K, target_rtol=1e-8)
    print(summary(cert))
    path = cert.write(out / "ac15.cert.json")
    print(f"certificate written to {path}")

    report = verify_file(path)
    print(f"independent check: {report.reason}")
    for name, ok in report.checks:
        print(f"  [{'ok' if ok else 'FAILED'}] {name}")
    mine = verify_file(path, plant=plant_blocks(plant), controller=controller_blocks(K))
    print(f"against my own plant and controller: verified = {mine.verified}")

    # tamper with the claimed upper bound: the digest no longer matches
    doc = json.loads(path.read_text())
    doc["claims"]["gamma_hi_decimal"] = "1.0"
    forged = out / "forged.cert.json"
    forged.write_text(json.dumps(doc))
    bad = verify_file(forged)
    print(f"forged copy: verified = {bad.verified} ({bad.reason})")
    assert report.verified and mine.verified and not bad.verified


if __name__ == "__main__":
    main()

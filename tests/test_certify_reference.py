"""Property test (issue 14): 2,040 generated loops against an independent exact reference.

Six families of 340 loops each (lightly damped, badly scaled, near the axis, defective, large
feedthrough, MIMO; 2 to 60 states, one loop in ten made unstable), certified with the default
options (budgets in candidates, no time limit), then every proven claim is checked against an
exact reference on the same data (:mod:`_hp_reference`: rigorous root isolation of the exact
characteristic polynomial for stability, the Hamiltonian test of Boyd, Balakrishnan and
Kabamba with rigorous root isolation for the norm):

* a certified loop must be stable, ``||G|| <= gamma_hi`` and ``gamma_lo <= ||G||``;
* ``stable = True`` without a bound (proven by eigenvalue enclosures or the exact
  Routh-Hurwitz criterion) must be stable;
* ``stable = False`` (proven) must have an eigenvalue with ``Re >= 0``.

A claim the reference refutes is a *false certificate*: there must be none. The reference's
power to refute is itself tested on every fourth tight certificate: ``gamma_lo (1 - 1e-6)`` as
an upper bound and ``gamma_hi (1 + 1e-6)`` as a lower bound must both be refuted. Each family
prints its row (certified, stability only, unstable proven, unknown, false, undecided, time)
and must certify at least :data:`MIN_RATE` of its loops that the reference calls stable.
Marked slow; CI runs it. Measured here: 290 s of CPU (certification 199 s, reference 88 s),
22 minutes of wall time on the 2-core machine under a load of about 6; 0 false certificates,
1,806 of the 1,873 stable loops certified (96.4 %), 0 undecided checks out of 5,703.
"""

from __future__ import annotations

import time

import pytest

from lmi_codesign.certify import certify_system

from _hp_reference import FAMILIES, check_lower, check_upper, generate, stability

LOOPS_PER_FAMILY = 340
#: Certification rate required among the loops the reference calls stable, per family
#: (measured: 311/311 lightly damped, 314/316 badly scaled, 310/310 near axis, 248/313
#: defective, 310/310 large D, 313/313 MIMO; the defective family's bounds fail where the
#: Jordan blocks make the Riccati candidate too ill-conditioned -- their stability is then
#: still proven, exactly -- which is honest).
MIN_RATE = {"lightly_damped": 0.95, "badly_scaled": 0.95, "near_axis": 0.95,
            "defective": 0.75, "large_D": 0.95, "mimo": 0.95}
#: At most this fraction of the checks may fall in the reference's undecided band.
MAX_UNDECIDED = 0.005


@pytest.mark.slow
@pytest.mark.parametrize("family", FAMILIES)
def test_certified_claims_against_high_precision_reference(family, capsys):
    tally = {"loops": 0, "certified": 0, "stable_only": 0, "unstable_proven": 0,
             "unknown": 0, "ref_stable": 0, "checks": 0, "undecided": 0, "power_checks": 0}
    false_claims, undecided = [], []
    t_cert = t_ref = 0.0
    for seed in range(LOOPS_PER_FAMILY):
        sys_, _ = generate(family, seed)
        c0 = time.process_time()
        b = certify_system(sys_)
        c1 = time.process_time()
        ref_stable = stability(sys_.A)
        tally["loops"] += 1
        tally["ref_stable"] += bool(ref_stable)
        if ref_stable is None:
            tally["undecided"] += 1
            undecided.append((sys_.name, "reference stability"))
        checks = []
        if b.certified:
            tally["certified"] += 1
            checks += [("stable", ref_stable), ("gamma_hi", check_upper(sys_, b.gamma_hi)),
                       ("gamma_lo", check_lower(sys_, b.gamma_lo))]
            if b.tightness is not None and b.tightness <= 1e-6 and tally["certified"] % 4 == 1:
                # the reference can refute: slightly wrong bounds must be refuted
                tally["power_checks"] += 1
                below = check_upper(sys_, b.gamma_lo * (1 - 1e-6))
                above = check_lower(sys_, b.gamma_hi * (1 + 1e-6))
                assert below is False and above is False, (sys_.name, below, above)
        elif b.stable is True:
            tally["stable_only"] += 1
            checks.append(("stable", ref_stable))
            if b.gamma_lo:
                checks.append(("gamma_lo", check_lower(sys_, b.gamma_lo)))
        elif b.stable is False:
            tally["unstable_proven"] += 1
            checks.append(("unstable", None if ref_stable is None else not ref_stable))
        else:
            tally["unknown"] += 1
        t_ref += time.process_time() - c1
        t_cert += c1 - c0
        for what, ok in checks:
            tally["checks"] += 1
            if ok is None:
                tally["undecided"] += 1
                undecided.append((sys_.name, what))
            elif not ok:
                false_claims.append((sys_.name, what, b.gamma_lo, b.gamma_hi, b.stable,
                                     b.reason))
    stable_loops = max(tally["ref_stable"], 1)
    rate = tally["certified"] / stable_loops
    with capsys.disabled():
        print(f"\n  {family:15s} loops {tally['loops']:4d} | certified {tally['certified']:4d} "
              f"({rate:6.1%} of {tally['ref_stable']} stable) | stability only "
              f"{tally['stable_only']:3d} | unstable proven {tally['unstable_proven']:3d} | "
              f"unknown {tally['unknown']:3d} | false {len(false_claims)} | undecided "
              f"{tally['undecided']}/{tally['checks']} | power checks {tally['power_checks']} | "
              f"CPU certify {t_cert:6.1f} s, reference {t_ref:6.1f} s")
    assert not false_claims, false_claims
    assert tally["undecided"] <= MAX_UNDECIDED * tally["checks"], undecided
    assert rate >= MIN_RATE[family], (family, tally)
    assert tally["power_checks"] > 0

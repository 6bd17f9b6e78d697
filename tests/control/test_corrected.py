"""The corrected law: its symbolic derivation from the derived model, exact zero tests."""

from __future__ import annotations

import sympy as sp

from analysis.control import corrected, laws
from models import derivation
from models import printed as pr
from models import symbols as s


def test_corrected_identities_are_symbolically_zero():
    d = corrected.derive_corrected()
    assert d.block_decoupled
    assert set(d.identities) >= {"energy_rate", "energy_conserved", "forward_acceleration",
                                 "yaw_acceleration", "heading_error", "heading_lyapunov"}
    assert all(v == 0 for v in d.identities.values()), d.identities
    assert all(v == 0 for v in d.unchanged.values()), d.unchanged


def test_corrected_nu1_misses_exactly_the_centripetal_term():
    """Corrected nu_1 = printed nu_1 - m l psid^2 sin(theta) (the brief's claim, verified)."""
    d = corrected.derive_corrected()
    diff = d.nu_1 - pr.LAW30_NU1.expr + s.m * s.l * s.psid**2 * sp.sin(s.theta)
    assert corrected.reduce_trig(diff) == 0
    # and the printed one is NOT equal (the test can fail)
    assert corrected.reduce_trig(d.nu_1 - pr.LAW30_NU1.expr) != 0


def test_corrected_a_d_differs_from_printed_in_sign_and_centripetal_term():
    d = corrected.derive_corrected()
    E, kE = pr.E_sw, pr.GAIN_SYMBOLS[0]
    th, thd, psd = s.theta, s.thetad, s.psid
    assert sp.simplify(sp.diff(d.a_d, kE) + sp.diff(pr.LAW30_AD.expr, kE)) == 0  # sign flipped
    assert sp.simplify(sp.diff(d.a_d, kE) - E * thd * sp.cos(th)) == 0
    assert sp.simplify(d.a_d.subs(kE, 0) - s.l * psd**2 * sp.sin(th)) == 0


def test_reduce_trig_detects_nonzero():
    assert corrected.reduce_trig(sp.sin(s.theta)**2 + sp.cos(s.theta)**2 - 1) == 0
    assert corrected.reduce_trig(sp.sin(2 * s.theta) - 2 * sp.sin(s.theta) * sp.cos(s.theta)) == 0
    assert corrected.reduce_trig(sp.sin(s.theta)**2 - sp.cos(s.theta)**2) != 0



def test_corrected_law_symbols_come_from_the_derivation():
    """The corrected vd(F) is the derived model's, not retyped: compare with mass_nu solve."""
    d = corrected.derive_corrected()
    red = derivation.reduced_model()
    nud = red.mass_nu.LUsolve(red.rhs_nu)
    assert corrected.reduce_trig(d.vd_of_F - nud[0]) == 0


def test_laws_evaluate_the_derived_equations():
    """The corrected law function evaluates exactly the derivation's equations."""
    assert laws.law_records("corrected") == corrected.derive_corrected().equations


def test_disk_cached_derivation_equals_a_fresh_one(root, tmp_path):
    """The pickled corrected law (derivation disk cache) reproduces one derived from scratch."""
    import subprocess
    import sys

    code = ("from analysis.control import corrected as c; d = c.derive_corrected(); "
            "print(repr(([repr(e) for e in d.equations], str(d.a_d), str(d.nu_1), "
            "str(d.tau), str(d.vd_of_F), str(d.thetadd_of_F), d.block_decoupled, "
            "sorted((k, str(v)) for k, v in d.identities.items()))))")
    env_cache = {"WMR_DERIVATION_CACHE": str(tmp_path), "PATH": "/usr/bin:/bin"}
    # the first run derives from scratch (the cache folder is empty) and writes the cache
    fresh = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True,
                           env=env_cache, timeout=300)
    assert fresh.returncode == 0, fresh.stderr
    assert list(tmp_path.glob("derivation-derive_corrected-*.pkl"))
    pickles = {f: f.stat().st_mtime_ns for f in tmp_path.glob("derivation-*.pkl")}
    # the second reads it (no file is rewritten) and prints the same
    cached = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                            text=True, env=env_cache, timeout=300)
    assert cached.returncode == 0, cached.stderr
    assert cached.stdout == fresh.stdout
    assert {f: f.stat().st_mtime_ns for f in tmp_path.glob("derivation-*.pkl")} == pickles

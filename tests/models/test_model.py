"""The derived model: the constraint as first integral, Jacobians, conversions, parameters."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from models import PAPER_PARAMS, ParameterError, ReducedParams, WheelParams, derivation, dynamics
from models import symbols as s


def test_paper_form_keeps_lateral_velocity_when_it_is_nonzero():
    """The 8-state DAE makes the lateral velocity a first integral (not a projection)."""
    f = dynamics.functions()
    p = dynamics.params_vector(PAPER_PARAMS)
    x8 = np.array([0.0, 0.0, 0.3, 1.0, 0.5, 0.7, 0.2, 0.1])
    w0 = float(f.lateral_velocity(x8))
    assert abs(w0) > 0.1
    from scipy.integrate import solve_ivp

    sol = solve_ivp(lambda t, x: np.asarray(f.f_paper(x, [0.3, 0.1], p)).ravel(), (0, 5), x8,
                    rtol=1e-12, atol=1e-12, method="DOP853")
    w = np.asarray(f.lateral_velocity(sol.y)).ravel()
    assert np.abs(w - w0).max() < 1e-9


def test_parameter_and_input_maps_match_textbook_differential_drive():
    wp = WheelParams(m_c=2.0, m_w=0.3, J_w1=0.004, J_w2=0.002, J_c=0.05, d=0.25, R=0.1,
                     l=0.8, m_p=0.2, g=9.81)
    rp = wp.reduced()
    # textbook: wheel spin inertia reflects as J_w1/R^2 per wheel into mass, J_w1 d^2/R^2 into yaw
    assert rp.M == pytest.approx(2.0 + 2 * 0.3 + 2 * 0.004 / 0.01, rel=1e-14)
    assert rp.J == pytest.approx(0.05 + 2 * 0.002 + 2 * 0.3 * 0.0625 + 2 * 0.004 * 0.0625 / 0.01,
                                 rel=1e-14)
    F, tau = derivation.input_map()
    assert sp.simplify(F - (s.tau_l + s.tau_r) / s.R) == 0
    assert sp.simplify(tau - s.d * (s.tau_r - s.tau_l) / s.R) == 0


@pytest.mark.parametrize("name", ["f_min", "f_paper"])
def test_casadi_jacobians_match_central_differences(name):
    f = dynamics.functions()
    fn = getattr(f, name)
    jac = f.jac_min if name == "f_min" else f.jac_paper
    rng = np.random.default_rng(7)
    p = np.array([1.3, 0.4, 0.05, 0.7, 9.81])
    for _ in range(5):
        if name == "f_min":
            x = rng.uniform(-1.5, 1.5, 7)
        else:
            x = np.asarray(f.min_to_paper(rng.uniform(-1.5, 1.5, 7))).ravel()
        u = rng.uniform(-1, 1, 2)
        A, B = (np.asarray(m) for m in jac(x, u, p))
        h = 1e-6
        A_fd = np.column_stack([(np.asarray(fn(x + h * e, u, p)) - np.asarray(fn(x - h * e, u, p)))
                                .ravel() / (2 * h) for e in np.eye(x.size)])
        B_fd = np.column_stack([(np.asarray(fn(x, u + h * e, p)) - np.asarray(fn(x, u - h * e, p)))
                                .ravel() / (2 * h) for e in np.eye(2)])
        assert np.abs(A - A_fd).max() < 1e-6 * (1 + np.abs(A).max())
        assert np.abs(B - B_fd).max() < 1e-6 * (1 + np.abs(B).max())


def test_state_conversions_round_trip():
    x7 = np.array([1.0, 2.0, 0.3, -0.4, 0.5, -0.6, 0.7])
    x8 = dynamics.minimal_to_paper(x7).ravel()
    assert x8[3] == pytest.approx(0.5 * np.cos(0.3))
    assert np.allclose(dynamics.paper_to_minimal(x8).ravel(), x7, atol=1e-15)


def test_minimal_and_paper_forms_agree():
    f = dynamics.functions()
    p = np.array([1.3, 0.4, 0.05, 0.7, 9.81])
    x7 = np.array([1.0, 2.0, 0.3, -0.4, 0.5, -0.6, 0.7])
    u = np.array([0.3, -0.2])
    d7 = np.asarray(f.f_min(x7, u, p)).ravel()
    d8 = np.asarray(f.f_paper(dynamics.minimal_to_paper(x7), u, p)).ravel()
    vd = d8[3] * np.cos(x7[2]) + d8[4] * np.sin(x7[2]) + x7[5] * (
        -x7[4] * np.cos(x7[2]) * np.sin(x7[2]) + x7[4] * np.sin(x7[2]) * np.cos(x7[2]))
    assert vd == pytest.approx(d7[4], abs=1e-12)
    assert d8[5] == pytest.approx(d7[5], abs=1e-12)
    assert d8[7] == pytest.approx(d7[6], abs=1e-12)


@pytest.mark.parametrize("field,value", [("M", -1.0), ("m", 0.0), ("J", -0.01), ("l", 0.0),
                                         ("g", -9.81), ("M", float("nan")), ("l", float("inf"))])
def test_parameter_validation_names_the_field(field, value):
    kw = PAPER_PARAMS.as_dict()
    kw[field] = value
    with pytest.raises(ParameterError, match=rf"params\.{field}"):
        ReducedParams(**kw)


def test_parameters_are_immutable():
    with pytest.raises(AttributeError):
        PAPER_PARAMS.M = 2.0  # type: ignore[misc]


def test_disk_cache_equals_a_fresh_derivation(root, tmp_path):
    """The pickled derivation cache reproduces a derivation done from scratch."""
    import subprocess
    import sys

    code = ("from models import derivation as d; r = d.reduced_model(); "
            "print(repr((str(r.mass_nu), str(r.rhs_nu), str(d.reduced_lambda()), "
            "sorted((k, str(v)) for k, v in d.energies().items()), "
            "[str(e) for e in d.wheel_torques_from_inputs()]))); "
            "from models import dynamics as y; f = y.functions(); x = [0.1 * i for i in range(7)]; "
            "x8 = [0.1 * i for i in range(8)]; u, p = [0.2, -0.3], [1.0, 0.5, 0.1, 0.4, 9.81]; "
            "print([str(f.f_min(x, u, p)), str(f.jac_min(x, u, p)), str(f.f_paper(x8, u, p)), "
            "str(f.jac_paper(x8, u, p)), str(f.lambda_min(x, u, p)), str(f.energy_paper(x8, p)), "
            "str(f.swing_up_min(x, p)), str(f.paper_to_min(x8)), str(f.lateral_velocity(x8))])")
    env_cache = {"WMR_DERIVATION_CACHE": str(tmp_path), "PATH": "/usr/bin:/bin"}
    # the first run derives from scratch (the cache folder is empty) and writes the cache
    fresh = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True, text=True,
                           env=env_cache, timeout=300)
    assert fresh.returncode == 0, fresh.stderr
    pickles = {f: f.stat().st_mtime_ns for f in tmp_path.glob("derivation-*.pkl")}
    for step in ("reduced_model", "energies", "functions"):
        assert list(tmp_path.glob(f"derivation-{step}-*.pkl"))
    # the second reads it (no file is rewritten) and prints the same
    cached = subprocess.run([sys.executable, "-c", code], cwd=root, capture_output=True,
                            text=True, env=env_cache, timeout=300)
    assert cached.returncode == 0, cached.stderr
    assert cached.stdout == fresh.stdout
    assert {f: f.stat().st_mtime_ns for f in tmp_path.glob("derivation-*.pkl")} == pickles


def test_derivation_cache_folder_and_off_switch(tmp_path, monkeypatch):
    monkeypatch.setenv(derivation.CACHE_ENV, "off")
    assert derivation._cache_path("reduced_model") is None
    monkeypatch.setenv(derivation.CACHE_ENV, str(tmp_path))
    path = derivation._cache_path("reduced_model")
    assert path.parent == tmp_path and path.name.startswith("derivation-reduced_model-")
    assert derivation._cache_path("reduced_model", salt="other") != path

"""The LQR study of the catch phase: controllability, the design and its robustness.

``python -m analysis lqr`` and the report section ``lqr`` show :func:`analyse`'s
:class:`LQRAnalysis`: the AD linearisation at the upright equilibrium (FD-checked),
the controllability rank and PBH test at the reported heading and at every
``[lqr] headings``, the uncontrollable (sideways) direction, the LQR of
:mod:`analysis.control.lqr`, the closed loop of perturbed plants under the nominal
gain (:func:`parameter_error_study`) and the Brockett gap.
"""

from __future__ import annotations

import inspect
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import casadi
import numpy as np
import scipy

from analysis.config import Config
from analysis.config.sections.lqr import LQRSettings
from analysis.control import linearize as lin_mod
from analysis.control.lqr import LQRDesign, cached_design
from analysis.numerics.disk_cache import content_key, pickled
from models import derivation, dynamics
from models.parameters import ReducedParams

CACHE_DIR = Path("build") / "lqr_study"
"""On-disk cache of :func:`cached_brockett_gap`, under the working directory's ``build/``."""
_BROCKETT_SOURCES = tuple(inspect.getfile(m) for m in (lin_mod, dynamics, derivation))
"""Files of the code :func:`analysis.control.linearize.brockett_gap` runs."""


@dataclass
class PerturbedCase:
    """Closed loop of a perturbed plant under the nominal gain.

    Attributes
    ----------
    label : str
        ``"nominal"``, ``"m +20%"``, ..., ``"corner m+l-M+"``.
    params : dict[str, float]
        The perturbed parameters.
    eigenvalues : numpy.ndarray
        Eigenvalues of ``Ac_true - Bc_true K_nominal`` (sorted).
    max_real : float
    stable : bool
        ``max_real < 0``.
    damping_min : float
        Smallest damping ratio ``-Re / |lambda|``.
    """

    label: str
    params: dict[str, float]
    eigenvalues: np.ndarray
    max_real: float
    stable: bool
    damping_min: float


def parameter_error_study(params: ReducedParams, dsg: LQRDesign, fraction: float = 0.2,
                          heading: float = 0.0) -> list[PerturbedCase]:
    """Eigenvalues of ``Ac_true - Bc_true K_nominal`` for ``m, l, M`` off by ``+-fraction``.

    One parameter at a time (6 cases) and the 8 corners of the ``(m, l, M)`` box,
    after the nominal case.

    Parameters
    ----------
    params : ReducedParams
        Nominal parameters.
    dsg : LQRDesign
        The nominal design (its gain ``K`` is kept).
    fraction : float
        Relative parameter error.
    heading : float
        Heading of the linearisation [rad].

    Returns
    -------
    list of PerturbedCase
    """
    cases: list[tuple[str, dict[str, float]]] = [("nominal", {})]
    for name in ("m", "l", "M"):
        for sgn in (+1, -1):
            cases.append((f"{name} {'+' if sgn > 0 else '-'}{fraction:.0%}",
                          {name: getattr(params, name) * (1 + sgn * fraction)}))
    for sm in (+1, -1):
        for sl in (+1, -1):
            for sM in (+1, -1):
                lab = "corner m{}l{}M{}".format(*("+" if q > 0 else "-" for q in (sm, sl, sM)))
                cases.append((lab, {"m": params.m * (1 + sm * fraction),
                                    "l": params.l * (1 + sl * fraction),
                                    "M": params.M * (1 + sM * fraction)}))
    out = []
    for label, ch in cases:
        pt = params.replace(**ch)
        lin = lin_mod.linearize(pt, heading)
        dec = lin_mod.controllable_decomposition(lin)
        ev = np.sort_complex(np.linalg.eigvals(dec.Ac - dec.Bc @ dsg.K))
        mr = float(np.max(ev.real))
        damp = float(np.min(-ev.real / np.maximum(np.abs(ev), 1e-300)))
        out.append(PerturbedCase(label, pt.as_dict(), ev, mr, mr < 0, damp))
    return out


@dataclass
class HeadingCheck:
    """Controllability at one heading (linearised at ``x = 3 cos psi0, y = -2``).

    ``pbh`` has one dict per distinct eigenvalue (``eigenvalue``, ``multiplicity``,
    ``rank``, ``controllable``, ``left_null_vectors`` signed towards the lateral direction).
    """

    heading: float
    rank: int
    fd_error: float
    uncontrollable: list[float]
    lateral_alignment: float
    pbh: list[dict[str, Any]]


@dataclass
class UncontrollableDirection:
    """One uncontrollable direction of the reported linearisation.

    Attributes
    ----------
    vector : list of float
        Unit vector in the minimal state, signed towards the lateral direction.
    lateral : numpy.ndarray
        The lateral direction ``(-sin psi0, cos psi0, 0, ..., 0)``.
    lateral_alignment : float
        ``|vector . lateral|`` (1 for the sideways offset).
    heading : float
        ``psi0`` [rad].
    """

    vector: list[float]
    lateral: np.ndarray
    lateral_alignment: float
    heading: float


@dataclass
class LQRAnalysis:
    """Everything the ``lqr`` command and report section show."""

    settings: LQRSettings
    lin: lin_mod.Linearization
    ctrb: lin_mod.Controllability
    dec: lin_mod.Decomposition
    design: LQRDesign
    K7: np.ndarray
    eig_closed_full: np.ndarray
    headings: list[HeadingCheck]
    perturbed: list[PerturbedCase]
    brockett: lin_mod.BrockettGap
    uncontrollable_directions: list[UncontrollableDirection]
    open_loop_eigenvalues: np.ndarray


def _canonical(v: np.ndarray, ref: np.ndarray) -> np.ndarray:
    v = np.asarray(v, float)
    return -v if float(v @ ref) < 0 else v


def _heading_check(params: ReducedParams, heading: float, fd_step: float) -> HeadingCheck:
    lin = lin_mod.linearize(params, heading, x=3.0 * math.cos(heading), y=-2.0, fd_step=fd_step)
    c = lin_mod.controllability(lin.A, lin.B)
    lat = lin_mod.lateral_direction(heading)
    unc = c.uncontrollable_basis
    u0 = _canonical(unc[:, 0], lat) if unc.shape[1] else np.zeros(7)
    align = float(np.linalg.norm(unc.T @ lat)) if unc.shape[1] else 0.0
    pbh = [{"eigenvalue": e.eigenvalue, "multiplicity": e.multiplicity, "rank": e.rank,
            "controllable": e.controllable,
            "left_null_vectors": [_canonical(np.real(np.asarray(v)), lat).tolist()
                                  for v in e.left_null_vectors]} for e in c.pbh]
    return HeadingCheck(float(heading), c.rank, lin.fd_error, u0.tolist(), align, pbh)


def uncontrollable_direction(params: ReducedParams, heading: float) -> np.ndarray:
    """The (first) uncontrollable direction at ``heading``, signed towards the lateral one.

    Zero if the linearisation is controllable.
    """
    L = lin_mod.cached_linearize(params, heading)
    c = lin_mod.controllability(L.A, L.B)
    if not c.uncontrollable_basis.shape[1]:
        return np.zeros(7)
    return _canonical(c.uncontrollable_basis[:, 0], lin_mod.lateral_direction(heading))


def cached_brockett_gap(params: ReducedParams, heading: float) -> lin_mod.BrockettGap:
    """:func:`analysis.control.linearize.brockett_gap` (a seeded least-squares search) with its
    default settings, cached on disk under :data:`CACHE_DIR`: keyed by the parameters, the
    heading, the library versions and the source of the code that computes it."""
    key = content_key((sorted(params.as_dict().items()), float(heading), np.__version__,
                       scipy.__version__, casadi.__version__), _BROCKETT_SOURCES)
    return pickled(CACHE_DIR / f"brockett-{key}.pkl", lin_mod.BrockettGap,
                   lambda: lin_mod.brockett_gap(params, heading))


def analyse(config: Config, settings: LQRSettings | None = None) -> LQRAnalysis:
    """Run the linearisation, controllability, LQR and robustness study.

    Parameters
    ----------
    config : Config
        Parameters.
    settings : LQRSettings, optional
        Default ``LQRSettings.from_config(config)``.

    Returns
    -------
    LQRAnalysis
    """
    st = settings or LQRSettings.from_config(config)
    params = config.params
    lin = lin_mod.linearize(params, st.heading, fd_step=st.fd_step)
    ctrb = lin_mod.controllability(lin.A, lin.B)
    dec = lin_mod.controllable_decomposition(lin, ctrb)
    dsg = cached_design(params, st)
    K7 = dsg.gain_on_minimal(st.heading)
    eig_full = np.sort_complex(np.linalg.eigvals(lin.A - lin.B @ K7))
    heads = [_heading_check(params, h, st.fd_step) for h in st.headings]
    pert = parameter_error_study(params, dsg, st.param_error, st.heading)
    brk = cached_brockett_gap(params, st.heading)
    lat = lin_mod.lateral_direction(st.heading)
    dirs = []
    for k in range(ctrb.uncontrollable_basis.shape[1]):
        v = _canonical(ctrb.uncontrollable_basis[:, k], lat)
        dirs.append(UncontrollableDirection(v.tolist(), lat, float(abs(v @ lat)), st.heading))
    ol = np.sort_complex(np.linalg.eigvals(lin.A))
    return LQRAnalysis(st, lin, ctrb, dec, dsg, K7, eig_full, heads, pert, brk, dirs, ol)

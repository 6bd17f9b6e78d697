"""Prose claims of Sections 4 (numerical simulations) and 5 (stability analysis)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from analysis.claims.prose import common as pc
from analysis.claims.prose.common import HAC, OK, Pair, claim, hold, record, rest, restate
from analysis.claims.prose.energy import in_D
from analysis.claims.prose.heading import energy_at, start_lateral_velocity
from analysis.claims.registry import ClaimResult, Session
from analysis.config import CONSTRAINT_TOL
from analysis.studies.simulate import ExperimentSettings, experiment_run

PSI_D_DDOT_TOL = 1e-6
"""``|psi_d ddot|`` above this on the aligned set refutes "(46) gives psi_d ddot = 0"."""


# ---------------------------------------------------------------- Section 4
ENERGY_BALANCE_TOL = 0.1
"""Largest ``|Delta(T + V) - W| / max(1 J, max |Delta(T + V)|)`` (W: the inputs' work, trapezoid
on the output grid, accurate to a few per cent) along a run, a stopped one over its first
:data:`BALANCE_WINDOW` of time, for which the plotted total energy is the model's.  Loose on
purpose: it tells the model's T + V from another quantity (off by O(1))."""
BALANCE_WINDOW = 0.9


@dataclass(frozen=True)
class EnergyTrace:
    """Total energy ``E_total`` = T + V [J] and input power ``F v + tau psidot`` [W] on one
    run's output grid ``t``, with the experiment's horizon ``t_final`` [s]."""

    law: str
    status: str
    t: np.ndarray
    E_total: np.ndarray
    power: np.ndarray
    t_final: float

    @classmethod
    def of(cls, run) -> EnergyTrace:
        """From a :class:`~analysis.simulation.single.SimulationResult`."""
        x = np.asarray(run.x_min)
        power = np.asarray(run.F) * x[:, 4] + np.asarray(run.tau) * x[:, 5]
        return cls(run.law, run.status, np.asarray(run.t), np.asarray(run.E_total), power,
                   float(run.t_final))

    def numbers(self) -> dict:
        dE = self.E_total - self.E_total[0]
        work = np.concatenate(([0.0], np.cumsum(0.5 * (self.power[1:] + self.power[:-1])
                                                * np.diff(self.t))))
        # a stopped run: the escape's last steps are coarse on the grid
        end = float(self.t[-1] if self.status == "completed" else BALANCE_WINDOW * self.t[-1])
        dE, work = dE[self.t <= end], work[self.t <= end]
        scale = max(1.0, float(np.max(np.abs(dE))))
        return {"status": self.status, "t_end": float(self.t[-1]), "t_final": self.t_final,
                "E_total_start": float(self.E_total[0]), "E_total_end": float(self.E_total[-1]),
                "E_total_max": float(np.max(self.E_total)),
                "E_total_min": float(np.min(self.E_total)),
                "balance_residual": float(np.max(np.abs(dE - work))) / scale,
                "balance_window_s": end,
                "n_samples": int(self.t.size)}


def _fig3_total_energy_inputs(session: Session) -> tuple:
    settings = ExperimentSettings.from_config(session.config, session.quick)
    return ({law: EnergyTrace.of(experiment_run(session.config, "section4", law, settings).base)
             for law in ("printed", "corrected")},)


@claim("prose.s4_fig3_total_energy", _fig3_total_energy_inputs)
def decide_fig3_total_energy(cid: str, traces: dict[str, EnergyTrace]) -> ClaimResult:
    """``traces``: law -> its Section 4 run's energy trace; the printed run decides (it must
    cover the horizon), unless its energy balance does not close (then ``inconclusive``)."""
    num = {law: tr.numbers() for law, tr in traces.items()} | {"tolerance": ENERGY_BALANCE_TOL}
    p = num["printed"]
    txt = "; ".join(f"{law}: T + V from {n['E_total_start']:.4g} J to {n['E_total_end']:.4g} "
                    f"J (max {n['E_total_max']:.4g} J), {n['status']} at t = {n['t_end']:.4g} "
                    f"s of {n['t_final']:g} s, energy balance residual "
                    f"{n['balance_residual']:.2g}"
                    for law, n in num.items() if law != "tolerance")
    balanced = p["balance_residual"] <= ENERGY_BALANCE_TOL
    return restate(
        cid, (), balanced and p["status"] == "completed"
        and p["t_end"] >= p["t_final"] * (1 - 1e-9), False,
        {"inconclusive": f"the energy balance does not close: {txt}",
         "holds": f"the total energy is defined over the whole run: {txt}",
         "fails": f"the total system energy of the paper's run cannot be plotted over the "
                  f"experiment: {txt}"},
        open_=not balanced, evidence=["simulated"], more={"fails": ["counterexample"]},
        numbers=num, only={"fails": {"witness": {"printed_run_end": {k: p[k] for k in (
            "status", "t_end", "E_total_end", "E_total_max")}}}},
        severity="changes-a-conclusion",
        severity_basis="the figure's energy curve ends where the run escapes")


@claim("prose.s4_initial_state_admissible",
       lambda session: (session.config.initial_state_dict(), session.config.params))
def decide_initial_state(cid: str, x8: dict[str, float], params) -> ClaimResult:
    hp = start_lateral_velocity(x8)
    lat = float(hp.value)
    e0 = energy_at(x8["theta"], x8["thetadot"], params)
    well = 2 * params.m * params.g * params.l
    inside = in_D(x8)
    e_psi0 = math.remainder(x8["psi"] - math.atan2(x8["y"], x8["x"]), 2 * math.pi)
    e_p0 = x8["x"] * math.cos(x8["psi"]) + x8["y"] * math.sin(x8["psi"])
    num = {"lateral_velocity": lat, "lateral_velocity_50_digits": hp.value,
           "constraint_tol": CONSTRAINT_TOL, "E0": e0, "share_of_well": -e0 / well,
           "in_D": inside, "e_psi0": e_psi0, "e_p0": e_p0}
    ok = abs(lat) <= CONSTRAINT_TOL
    caveats = (f"E(0) = {e0:.4g} J ({100 * -e0 / well:.0f} % of the 2 m g l well: a short "
               f"swing-up); the start is {'inside' if inside else 'outside'} the paper's D (28); "
               f"e_psi(0) = {e_psi0:.4g} rad and e_p(0) = {e_p0:.4g} m (heading not aimed away)")
    return record(
        cid, verdict="holds" if ok else "fails",
        summary=(
            f"lateral velocity -xdot sin psi + ydot cos psi = {lat:.3g} m/s at the start (50 "
            f"digits, the float pi), within {CONSTRAINT_TOL:g}: a state of the constrained system"
            f"{'' if ok else ' -- NOT'}; {caveats}"),
        evidence=["symbolic"], numbers=num, severity="changes-the-motion",
        severity_basis="the start would violate (9), the runs would not be of the model")


def from_section4(cid: str, s4: dict[str, list[ClaimResult]], holds: str | None, fails: str,
                  basis: str, note: str, tail: str = "", **kw) -> ClaimResult:
    """A claim on what the Section 4 runs show, from their claims (law -> records): ``holds``
    if the printed law's all hold, ``holds-after-correction`` if the corrected law's do, else
    ``inconclusive`` if none fails.  Summaries: ``holds`` (default: the rested verdicts);
    ``fails`` + the verdicts + ``tail``, with ``note``."""
    rests = tuple(r for rs in s4.values() for r in rs)
    txt = pc.listing(rests, lambda r: r.id)
    return restate(
        cid, rests, hold(*s4["printed"]), hold(*s4["corrected"]),
        {"holds": holds or txt, HAC: txt, "fails": f"{fails}: {txt}{tail}",
         "inconclusive": f"no claim fails, not all hold: {txt}"},
        open_=not any(r.verdict == "fails" for r in rests), evidence=["simulated"],
        more={"fails": ["counterexample"]}, severity="changes-a-conclusion",
        severity_basis=basis, correction={"kind": "law change", "text": "the corrected law"},
        only={"fails": {"notes": [note]}}, **kw)


def decide_figure(cid: str, s4: dict[str, list[ClaimResult]]) -> ClaimResult:
    """A figure's content claim from the Section 4 claims it shows (per law)."""
    return from_section4(
        cid, s4, None, "the reproduced runs do not show what the caption implies",
        "the figure is the paper's evidence of effectiveness",
        "The paper's figure is empty (\\includegraphics{ }); a comparison with it is not "
        "possible. The suite's reproduction is in the simulate section.")


FIGURES = {"prose.s4_fig2_state_evolution": ("bounded", "avoids_singularity", "upright",
                                             "regulation"),
           "prose.s4_fig3_path_phase_energy": ("swing_up", "regulation")}
"""Figure claim -> the kinds of Section 4 claims its figure shows (:func:`decide_figure`)."""
for _cid, _kinds in FIGURES.items():
    claim(_cid, lambda session, kinds=_kinds: (pc.section4(session, kinds),))(decide_figure)


# ---------------------------------------------------------------- Section 5
@claim("prose.s5_pd_terms_break_energy_lyapunov",
       lambda session: (pc.per_law(session, "lyapunov.eq27"),))
def decide_pd_break(cid: str, eq27: Pair) -> ClaimResult:
    pd = {r.law: r.numbers.get("with_pd_terms") or {} for r in eq27}
    num = {law: {k: v.get(k) for k in ("verdict", "max_vdot", "violation_fraction",
                                       "n_samples", "terms")} for law, v in pd.items()}
    frac = [v.get("violation_fraction") for v in pd.values()]
    if any(f is None for f in frac):
        return record(cid, verdict="inconclusive", summary="no with-PD sign check in lyapunov.eq27",
                      evidence=["sampled"], numbers=num, rests=eq27)
    return restate(
        cid, eq27, any(f > 0 for f in frac), False,
        {"holds": "with the PD terms V_E dot > 0 on "
                  + ", ".join(f"{100 * v['violation_fraction']:.0f} % ({law}, max "
                              f"{v['max_vdot']:.3g})" for law, v in pd.items())
                  + " of the sampled states: the energy argument no longer applies, as the "
                    "paper concedes",
         "fails": "V_E dot <= 0 at every sample even with the PD terms"},
        open_=False, evidence=["sampled"], more={"holds": ["counterexample"]}, numbers=num,
        severity="cosmetic", severity_basis="the paper would merely have missed an easier proof")


@claim("prose.s5_heading_tends_to_constant",
       lambda session: (rest(session, "lyapunov.eq43_46", "corrected"),
                        rest(session, "roa.hybrid.critically_damped")))
def decide_heading_constant(cid: str, eq43: ClaimResult, hybrid: ClaimResult) -> ClaimResult:
    off = eq43.numbers.get("max_psi_d_ddot_off_ray")
    num = {"max_psi_d_ddot_aligned_not_on_ray": off, "tolerance": PSI_D_DDOT_TOL}
    if off is None:
        return record(cid, verdict="inconclusive",
                      summary="lyapunov.eq43_46 has no off-ray psi_d ddot",
                      evidence=["sampled"], numbers=num, rests=(eq43, hybrid))
    works = hybrid.verdict == "holds"
    return restate(
        cid, (eq43, hybrid), off <= PSI_D_DDOT_TOL, False,
        {"holds": "psi_d ddot vanishes wherever (46) holds",
         "fails": f"(46) makes psi_d dot = 0 but not psi_d ddot: with psi = psi_d and (46) at an "
                  f"instant psi_d ddot reaches {off:.3g} rad/s^2 ({eq43.id}); and psi_d dot -> 0 "
                  f"alone does not make psi converge; as an outcome psi does settle in the "
                  f"working corrected design ({hybrid.id}: {hybrid.verdict})"},
        open_=False, evidence=["sampled"], more={"fails": ["counterexample", "simulated"]},
        numbers=num, severity="cosmetic" if works else "changes-a-conclusion",
        severity_basis=("the inference is invalid but its conclusion holds in the working "
                        "design" if works else
                        "the inference is invalid and no run shows the conclusion"))


@claim("prose.s5_reduction_to_1d_cart_pole",
       lambda session: (pc.per_law(session, "lyapunov.eq51"),
                        rest(session, "floquet.eq51_reduction"),
                        rest(session, "model.cartpole_limit")))
def decide_reduction(cid: str, eq51: Pair, ray: ClaimResult, cartpole: ClaimResult
                     ) -> ClaimResult:
    txt, corr = pc.listing((*eq51, ray, cartpole), pc.tagged), ray.correction or {}
    return restate(
        cid, (*eq51, ray, cartpole), hold(eq51[0]), ray.verdict in OK and hold(cartpole),
        {"holds": txt, "fails": txt,
         HAC: f"(51) as printed does not follow; the corrected reduction on the ray (s > 0) "
              f"does, and it is a cart-pole: {txt}"},
        evidence=["sampled", "symbolic"],
        correction={"kind": "restricted claim", "record": ray.id,
                    "text": "restricted to the invariant ray s > 0, with the equation that does "
                            "follow from (40) there (recorded by lyapunov.eq51 and "
                            "floquet.eq51_reduction) in place of the printed (51)"
                            + (f"; {corr['text']}" if corr.get("text") else "")},
        notes=["'One dimension' is loose: the reduced system is (s, theta), 4 states; 'at "
               "steady state' means on the invariant ray, not at an equilibrium."])


@claim("prose.s5_stability_by_floquet_chung_hauser",
       lambda session: (rest(session, "floquet.chung_hauser"),
                        rest(session, "floquet.homoclinic_limit")))
def decide_floquet(cid: str, ch: ClaimResult, hom: ClaimResult) -> ClaimResult:
    return record(
        cid, verdict=ch.verdict,
        summary=f"{ch.id}: {ch.verdict} ({ch.summary[:260]}); {hom.id}: {hom.verdict}",
        evidence=["simulated", "fit"], rests=(ch, hom),
        severity=pc.worst_severity((ch,)), severity_basis="the severity of floquet.chung_hauser",
        correction=ch.correction or {"kind": "restricted claim", "text": ch.summary[:200]})


@claim("prose.s5_task_achieved_by_the_argument",
       lambda session: ((rest(session, "lyapunov.eq39", "printed"),
                         rest(session, "lyapunov.eq43_46", "printed"),
                         rest(session, "lyapunov.eq51", "printed"),
                         rest(session, "floquet.chung_hauser")),))
def decide_argument(cid: str, links: tuple[ClaimResult, ...]) -> ClaimResult:
    txt = pc.listing(links, pc.tagged)
    failing = [r.id for r in links if r.verdict == "fails"]
    return restate(
        cid, links, hold(*links), False,
        {"holds": txt, "inconclusive": f"no link fails, not all hold: {txt}",
         "fails": f"{len(failing)} of {len(links)} links fail: {txt}"},
        open_=not failing, evidence=["sampled", "simulated"], severity="changes-a-conclusion",
        severity_basis="a chain of inferences with a failing link proves nothing",
        only={"fails": {"numbers": {"failing_links": failing}, "notes": [
            "The argument also never shows that the ray is reached, nor treats s < 0 or the "
            "catch."]}})

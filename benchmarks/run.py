"""Benchmarks of the compiled batch simulator (``make bench`` = ``python -m benchmarks``).

Issue 11: benchmark what users run, against the peers they would pick.

Workloads (:mod:`benchmarks.workloads`): **W1** the corrected law with the paper's
gains (every start diverges or goes singular within a few seconds), **W2** the
same loop with ``k_p = k_v = 0`` on the starts that run the whole 20 s horizon,
**W3** the tuned hybrid (swing-up, switch, catch).  Measured in one run, side by side
(:mod:`benchmarks.peers`), every peer on the identical vector field and the
same per-start spans:

* batch (compiled) RK45 rtol 1e-6 / atol 1e-9 and DOP853 rtol 1e-9 / atol 1e-12,
  1 core and all cores;
* SciPy ``solve_ivp`` (same method and tolerances; RHS the CasADi Function from
  Python, and the compiled C RHS through ctypes), python-control
  ``input_output_response`` (defaults), CasADi ``integrator`` CVODES (Adams) mapped
  over the starts -- single-threaded, on the first ``n_ref`` starts (CVODES on ``4 n_ref``);
* diffrax ``Dopri5`` (vs RK45) and ``Dopri8`` (vs DOP853), same tolerances,
  ``jax.vmap`` over all starts in chunks up to the whole workload (best chunk size
  reported, steady-state time: the minimum of :data:`DIFFRAX_REPS` runs after a warm-up,
  compile time apart), XLA limited to one thread, with the vector field written by hand
  in JAX (:mod:`benchmarks.handwritten`: the peer at its best) and, as a second row, the
  CasADi graph replayed op by op; only when jax + diffrax are installed (the ``bench``
  extra) and only after :mod:`benchmarks.jax_rhs` has checked that each right-hand side
  agrees with the CasADi one at 1000 seeded states to 1e-12.

Reported per workload and peer: trajectories per second *per core* (per CPU
second for diffrax), the ratio ``peer time / batch time`` on the same starts
(the batch with the same method and tolerance, 1 core), accuracy (max over
``n_acc`` starts of ``|x - x_ref| / (1 + |x_ref|)`` at the end of the span,
reference ``solve_ivp`` DOP853 rtol = atol = 1e-12 on the compiled C RHS through ctypes
(checked first against the CasADi RHS at 1000 seeded states to 1e-12), failures
counted apart), the same at *equal accuracy* for CVODES and diffrax (the loosest
tolerance of ``rtol x LADDER`` whose error on the accuracy starts is at most the
batch's, then timed; solve_ivp runs the batch's own algorithm and matches its
accuracy already), RHS evaluations per trajectory, the batch's fraction of the
compute limit (RHS evaluations x measured cost of one compiled RHS / time per
trajectory; the scalar cost measured around one state and, in the note, over 1000
distinct states, and the fraction of the *lane* limit: RHS evaluations x the cost per
trajectory of the lane RHS the integrator calls, ``batch.LANES`` trajectories at once),
its scaling 1..all cores, and the start-up (wall) time of
``python -m analysis`` commands in a subprocess (warm cache: one untimed run first),
with the bare interpreter and ``import analysis.cli`` timed the same way.

Levers measured as rows of their own: the batch with the PI step-size controller
(``step_beta`` = :data:`PI_BETA`, same tolerances; ratio = its speed-up over the
batch row with SciPy's controller, accuracy on the same starts).

Cold costs (:mod:`benchmarks.cold`, skipped by ``--no-cold`` and ``--quick``): a fresh
clone's first ``make venv``, ``make report`` and ``make test`` as wall times, with the
report's per-section times and the tests' seconds per folder and slowest tests.

Prints a table and writes ``benchmarks/results/latest.json`` relative to the working
directory (git-ignored; the sweep section of the report reads it from there).
The machine is shared: numbers are noisy; the load average is recorded.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from analysis.config.io import progress, to_jsonable  # noqa: E402
from analysis.simulation import batch  # noqa: E402
from benchmarks import cold, jax_rhs  # noqa: E402  (jax_status sets XLA flags before jax loads)
from benchmarks.sos_bench import sos_rows, sos_text  # noqa: E402

RESULTS = Path("benchmarks") / "results"
"""Where the results go, relative to the working directory (read by the sweep report)."""
SEED = 20260707
CASES = {"RK45": (1e-6, 1e-9), "DOP853": (1e-9, 1e-12)}
REFERENCE_RHS = "compiled"
"""RHS of the accuracy reference (``solve_ivp`` DOP853, rtol = atol = 1e-12): the compiled C
closed loop through ctypes, about 8x cheaper than the CasADi Function from Python (the W1 and
W2 references, quick mode; the accuracies agree to 1e-12 relative); its agreement with the
CasADi RHS is checked per workload (``reference_rhs_agreement``, 2e-16 measured)."""
DIFFRAX = {"RK45": "Dopri5", "DOP853": "Dopri8"}
DIFFRAX_CHUNKS = (8, 32, 128, 512)
"""Chunk sizes of the diffrax peer's ``jax.vmap`` (and the whole workload)."""
DIFFRAX_REPS = 3
"""Timed runs per diffrax chunk after the warm-up; the minimum is reported."""
TARGETS = {"python-control": 100.0, "solve_ivp": 50.0, "diffrax": 10.0, "compute_limit": 0.9}
"""Goals shown in the table's target column (issue 11: >= 10x diffrax per core at equal or
better accuracy on W2 and W3, >= 0.9 of the scalar compute limit)."""
RELAXED = batch.Bounds(singular_radius=1e-9, position_bound=1e12, speed_bound=1e12,
                       rate_bound=1e12)
PI_BETA = 0.04
"""beta of the PI step-size controller measured as a lever (Hairer's DOPRI5 default)."""
LADDER = (10.0, 1.0, 0.1, 0.01, 1e-3)
"""Tolerance factors (loosest first) tried to match a peer to the batch's accuracy."""
IMPORT_COMMANDS = {
    "python -c pass (interpreter)": ["-c", "pass"],
    "import analysis.cli": ["-c", "import analysis.cli"],
}
"""Start-up parts timed like the commands: the bare interpreter and the CLI's imports."""
STARTUP_COMMANDS = {
    "config": ["config"],
    "lqr --json": ["lqr", "--json"],
    "sweep --grid theta --controller hybrid --json": ["sweep", "--grid", "theta",
                                                      "--controller", "hybrid", "--json"],
}


def cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _timed(fn, min_time: float = 0.3, max_reps: int = 50):
    """Best-of-repeats wall time of ``fn()`` (at least one call, ~min_time in total)."""
    best, total, reps, out = float("inf"), 0.0, 0, None
    while reps < max_reps and (reps == 0 or total < min_time):
        t0 = time.perf_counter()
        out = fn()
        dt_ = time.perf_counter() - t0
        best, total, reps = min(best, dt_), total + dt_, reps + 1
    return best, out


def _err(Y, ref):
    """(max relative final-state error over the finite rows, number of failed rows)."""
    bad = ~np.all(np.isfinite(Y), axis=1)
    if bad.all():
        return float("inf"), int(bad.sum())
    e = np.abs(Y[~bad] - ref[~bad]) / (1.0 + np.abs(ref[~bad]))
    return float(np.max(e)), int(bad.sum())


def _r(v, d=4):
    return float(f"{v:.{d}g}") if isinstance(v, float) and np.isfinite(v) else v


def startup_times(quick: bool) -> dict:
    """Wall time of ``python -m analysis <command>`` in a subprocess (warm: one untimed run)."""
    out = {}
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    todo = [(k, [sys.executable, *a]) for k, a in IMPORT_COMMANDS.items()]
    todo += [(k, [sys.executable, "-m", "analysis", *a]) for k, a in STARTUP_COMMANDS.items()]
    with tempfile.TemporaryDirectory(prefix="bench_startup_") as tmp:
        for name, cmd in todo:
            args = cmd[3:] if cmd[1:3] == ["-m", "analysis"] else cmd[1:]
            if quick and name not in ("config", *IMPORT_COMMANDS):
                out[name] = {"skipped": "--quick"}
                continue
            if args[0] == "sweep":
                cmd += ["--out", tmp]  # keep build/sweep untouched
            progress(f"[bench] start-up: {name} ...")
            times, rc = [], 0
            for rep in range(1 if quick else 3):
                t0 = time.perf_counter()
                p = subprocess.run(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                                   stderr=subprocess.DEVNULL, check=False)
                if rep > 0 or quick:
                    times.append(time.perf_counter() - t0)
                rc = rc or p.returncode
            out[name] = {"wall_s": min(times), "runs": len(times), "returncode": rc,
                         "warm": not quick}
    return out


class Bench:
    """One benchmark run (see the module docstring)."""

    def __init__(self, n, n_ref, n_acc, quick):
        self.n, self.n_ref, self.n_acc, self.quick = n, n_ref, n_acc, quick
        self.rows: list[dict] = []
        self.jax_ok, self.jax_msg = jax_rhs.jax_status()
        self.skipped: list[str] = [] if self.jax_ok else [f"diffrax rows: {self.jax_msg}"]

    def row(self, **kw):
        self.rows.append(kw)

    @staticmethod
    def equal_accuracy(rtol, atol, target, err_at):
        """Loosest ``(rtol, atol) x LADDER`` factor whose error (no failures) is at most
        ``target``: ``((rtol, atol, error) or None, tried)``."""
        tried = []
        for f in LADDER:
            r, a = rtol * f, atol * f
            e, nf = err_at(r, a)
            tried.append({"rtol": r, "atol": a, "accuracy": e, "failed": nf})
            if nf == 0 and e <= target:
                return (r, a, e), tried
        return None, tried

    def equal_row(self, wl, label, m, hit, tried, n, t_peer, t_batch, rhs=None, extra="",
                  target=""):
        if hit is None:
            self.row(workload=wl.key, peer=f"{label} at equal accuracy: not reached", n=n,
                     note=f"no tolerance in rtol x {LADDER} reached the batch {m} accuracy; "
                          f"tried {[(t['rtol'], _r(t['accuracy'], 3)) for t in tried]}")
            return
        self.row(workload=wl.key, peer=f"{label} at equal accuracy (rtol {hit[0]:.0e})", n=n,
                 accuracy=hit[2], traj_per_s=n / t_peer, ratio=t_peer / t_batch,
                 rhs=rhs if rhs is not None else "", target=target,
                 note=f"loosest rtol x {LADDER} with error <= batch {m}'s; vs batch {m} on "
                      f"the same starts, 1 core{extra}")

    # ------------------------------------------------------------ workload
    def workload(self, wl) -> dict:
        from benchmarks import peers

        d = {"title": wl.title, "description": wl.description, "source": wl.source}
        progress(f"[bench] {wl.key}: batch on {len(wl.X)} starts ...")
        r0 = wl.simulate(method="RK45", rtol=1e-6, atol=1e-9, workers=None)
        wl.T = r0.t_end.copy()
        if wl.hybrid:
            keep = np.flatnonzero(r0.caught & (r0.n_switches == 1))
            d["status_all_starts"] = r0.status_counts()
            d["kept"] = (f"{len(keep)} of {len(wl.X)} starts (caught after exactly one switch; "
                         "the peers integrate swing-up then LQR over the batch's spans)")
            wl.t_switch = r0.t_switch.copy()
            wl = wl.subset(keep)
        n = len(wl.X)
        d["n"] = n
        # ---- batch: all cores and 1 core
        base, bt = {}, {}
        for m, (rtol, atol) in CASES.items():
            t_all, r_all = _timed(lambda m=m, r=rtol, a=atol: wl.simulate(
                method=m, rtol=r, atol=a, workers=None), 0.1 if self.quick else 1.0, 3)
            t_one, r_one = _timed(lambda m=m, r=rtol, a=atol: wl.simulate(
                method=m, rtol=r, atol=a, workers=1), 0.1 if self.quick else 0.5, 2)
            assert r_all.raw.tobytes() == r_one.raw.tobytes()  # determinism across workers
            base[m], bt[m] = r_one, t_one
            d[f"batch {m}"] = {"all_cores_s": t_all, "one_core_s": t_one,
                               "traj_per_s_core": n / t_one, "traj_per_s_all": n / t_all,
                               "nfev_per_traj": float(np.mean(r_one.nfev)),
                               "steps_per_traj": float(np.mean(r_one.n_steps)),
                               "status": r_one.status_counts(),
                               "mean_t_end": float(np.mean(r_one.t_end))}
        # ---- accuracy on n_acc starts
        ia = np.arange(min(self.n_acc, n))
        wa = wl.subset(ia)
        progress(f"[bench] {wl.key}: reference DOP853 rtol 1e-12 on {len(ia)} starts ...")
        d["reference_rhs_agreement"] = peers.rhs_agreement(wl)
        ref, _ = peers.solve_ivp_run(wa, "DOP853", 1e-12, 1e-12, REFERENCE_RHS)
        acc, fails = {}, {}

        def acc_of(name, Y):
            acc[name], fails[name] = _err(Y, ref)

        for m, (rtol, atol) in CASES.items():
            if wl.hybrid:
                # the batch ends at its own catch time after its own switch: compare with the
                # reference over those spans (the peers use the RK45 batch's spans)
                rb = wl.simulate(wa.X, method=m, rtol=rtol, atol=atol)
                Yb = rb.x_final
                if m != "RK45":
                    wb = wl.subset(ia)
                    wb.T, wb.t_switch = rb.t_end.copy(), rb.t_switch.copy()
                    ok = (rb.n_switches == 1) & rb.caught
                    ref_m = np.full_like(ref, np.nan)
                    ref_m[ok] = peers.solve_ivp_run(wb.subset(np.flatnonzero(ok)), "DOP853",
                                                    1e-12, 1e-12, REFERENCE_RHS)[0]
                    Yb = np.where(ok[:, None], Yb, np.nan)
                    acc[f"batch {m}"], fails[f"batch {m}"] = _err(Yb, ref_m)
                else:
                    acc_of(f"batch {m}", Yb)
            else:
                Yb = np.array([wl.simulate(wa.X[i:i + 1], method=m, rtol=rtol, atol=atol,
                                           t_final=float(wa.T[i]), bounds=RELAXED).x_final[0]
                               for i in range(len(ia))])
                acc_of(f"batch {m}", Yb)
            acc_of(f"solve_ivp {m}", peers.solve_ivp_run(wa, m, rtol, atol)[0])
            if not wl.hybrid:
                acc_of(f"cvodes {m}", peers.cvodes_run(wa, rtol, atol)[0])
        if not wl.hybrid:
            acc_of("python-control", peers.python_control_run(wa)[0])
        d["accuracy"], d["accuracy_failed_runs"] = acc, fails
        for m in CASES:
            self.row(workload=wl.key, peer=f"batch {m} rtol {CASES[m][0]:g}, 1 core", n=n,
                     accuracy=acc[f"batch {m}"], traj_per_s=n / bt[m], ratio=1.0,
                     rhs=d[f"batch {m}"]["nfev_per_traj"],
                     note=f"all cores: {n / d[f'batch {m}']['all_cores_s']:.0f} traj/s; "
                          f"status {_status_short(base[m].status_counts())}")
        # ---- lever: the PI step-size controller, same tolerances, against the rows above
        for m, (rtol, atol) in CASES.items():
            t_pi, r_pi = _timed(lambda m=m, r=rtol, a=atol: wl.simulate(
                method=m, rtol=r, atol=a, workers=1, step_beta=PI_BETA),
                0.1 if self.quick else 0.5, 2)
            e_pi, f_pi = self.batch_error(wl, wa, ia, ref, m, rtol, atol, step_beta=PI_BETA)
            d[f"batch {m} PI"] = {"one_core_s": t_pi, "traj_per_s_core": n / t_pi,
                                  "nfev_per_traj": float(np.mean(r_pi.nfev)),
                                  "rejected_per_traj": float(np.mean(r_pi.n_rejected)),
                                  "accuracy": e_pi, "accuracy_failed": f_pi,
                                  "step_beta": PI_BETA}
            self.row(workload=wl.key, peer=f"batch {m} rtol {rtol:g}, PI step control (beta "
                     f"{PI_BETA:g}), 1 core", n=n, accuracy=e_pi, traj_per_s=n / t_pi,
                     ratio=bt[m] / t_pi, rhs=float(np.mean(r_pi.nfev)),
                     note=f"lever: ratio = speed-up over the batch {m} row (SciPy's controller);"
                          f" rejected steps/traj {np.mean(r_pi.n_rejected):.1f} vs "
                          f"{np.mean(base[m].n_rejected):.1f}; accuracy failures {f_pi}")
        # ---- serial peers on n_ref starts
        ir = np.arange(min(self.n_ref, n))
        wr = wl.subset(ir)
        for m, (rtol, atol) in CASES.items():
            tb, rb = _timed(lambda m=m, r=rtol, a=atol: wl.simulate(
                wr.X, method=m, rtol=r, atol=a, workers=1), 0.3, 30)
            kinds = [("compiled", "compiled C RHS via ctypes"),
                     ("casadi", "CasADi Function RHS from Python")]
            for kind, label in kinds:
                progress(f"[bench] {wl.key}: solve_ivp {m} ({kind} RHS) on {len(ir)} starts ...")
                ts, (_, nf) = _timed(lambda m=m, r=rtol, a=atol, k=kind:
                                     peers.solve_ivp_run(wr, m, r, a, k), 0.0, 1)
                self.row(workload=wl.key, peer=f"solve_ivp {m} rtol {rtol:g} ({label})",
                         n=len(ir), accuracy=acc[f"solve_ivp {m}"], traj_per_s=len(ir) / ts,
                         ratio=ts / tb, rhs=nf / len(ir),
                         target=f">= {TARGETS['solve_ivp']:g}x per core",
                         note=f"vs batch {m} on the same starts, 1 core ({len(ir) / tb:.0f} "
                              f"traj/s, {np.mean(rb.nfev):.0f} RHS/traj)")
            if not wl.hybrid:
                ic = np.arange(min(4 * self.n_ref, n))
                wc = wl.subset(ic)
                tbc, _ = _timed(lambda m=m, r=rtol, a=atol, wc=wc: wl.simulate(
                    wc.X, method=m, rtol=r, atol=a, workers=1), 0.3, 30)
                progress(f"[bench] {wl.key}: CasADi CVODES rtol {rtol:g} on {len(ic)} starts ...")
                tc, _ = _timed(lambda r=rtol, a=atol, wc=wc: peers.cvodes_run(wc, r, a), 0.0, 1)
                _, nfc = peers.cvodes_run(wa, rtol, atol, count_nfev=True)
                self.row(workload=wl.key, peer=f"CasADi integrator CVODES (Adams) rtol {rtol:g},"
                         " map serial", n=len(ic), accuracy=acc[f"cvodes {m}"],
                         traj_per_s=len(ic) / tc, ratio=tc / tbc, rhs=nfc / len(ia),
                         note=f"vs batch {m} on the same starts, 1 core; RHS/traj counted on "
                              f"the {len(ia)} accuracy starts; failed "
                              f"{fails[f'cvodes {m}']}/{len(ia)}")
                hit, tried = self.equal_accuracy(
                    rtol, atol, acc[f"batch {m}"],
                    lambda r, a: _err(peers.cvodes_run(wa, r, a)[0], ref))
                d[f"cvodes {m} equal accuracy"] = {"hit": hit, "tried": tried}
                if hit is None:
                    self.equal_row(wl, "CasADi CVODES (Adams)", m, None, tried, len(ic), 0, 0)
                else:
                    tq, _ = _timed(lambda h=hit, wc=wc: peers.cvodes_run(wc, h[0], h[1]), 0.0, 1)
                    _, nfq = peers.cvodes_run(wa, hit[0], hit[1], count_nfev=True)
                    self.equal_row(wl, "CasADi CVODES (Adams)", m, hit, tried, len(ic), tq, tbc,
                                   rhs=nfq / len(ia))
        if not wl.hybrid:
            progress(f"[bench] {wl.key}: python-control (defaults) on {len(ir)} starts ...")
            tb, _ = _timed(lambda: wl.simulate(wr.X, method="RK45", rtol=1e-6, atol=1e-9,
                                               workers=1), 0.3, 30)
            tc, _ = _timed(lambda: peers.python_control_run(wr), 0.0, 1)
            self.row(workload=wl.key, peer="python-control input_output_response (defaults: "
                     "RK45 rtol 1e-3)", n=len(ir), accuracy=acc["python-control"],
                     traj_per_s=len(ir) / tc, ratio=tc / tb,
                     target=f">= {TARGETS['python-control']:g}x per core",
                     note=f"vs batch RK45 rtol 1e-6 (1 core); {fails['python-control']} of "
                          f"{len(ia)} accuracy runs failed and are excluded from its error")
        # ---- diffrax on all starts
        if self.jax_ok:
            d["diffrax"] = self.diffrax(wl, base, bt, ia, ref, acc, fails)
        # ---- compute-limit fraction of the batch
        for m in CASES:
            b = d[f"batch {m}"]
            t_traj = b["one_core_s"] / n
            frac = b["nfev_per_traj"] * self.cost / t_traj
            b["compute_limit_fraction"] = frac
            b["lane_compute_limit_fraction"] = b["nfev_per_traj"] * self.cost_lanes / t_traj
            self.row(workload=wl.key, peer=f"compute-limit fraction, batch {m}", n=n, ratio=frac,
                     target=f">= {TARGETS['compute_limit']:g}",
                     note=f"{b['nfev_per_traj']:.0f} RHS/traj x {self.cost * 1e9:.0f} ns = "
                          f"{b['nfev_per_traj'] * self.cost * 1e6:.1f} us vs "
                          f"{t_traj * 1e6:.1f} us per trajectory (scalar RHS cost; over 1000 "
                          f"distinct states {self.cost_states * 1e9:.0f} ns: "
                          f"{b['nfev_per_traj'] * self.cost_states / t_traj:.3f}); the "
                          f"integrator evaluates {batch.LANES} trajectories per call: lane RHS "
                          f"{self.cost_lanes * 1e9:.0f} ns per trajectory-evaluation, fraction "
                          f"of that limit {b['lane_compute_limit_fraction']:.3f}")
        return d

    def batch_error(self, wl, wa, ia, ref, m, rtol, atol, **extra):
        """Final-state error of the batch on the accuracy starts ``wa`` (its own spans for W3,
        reference recomputed on them): ``(error, failed)`` as :func:`_err`."""
        from benchmarks import peers

        if not wl.hybrid:
            Yb = np.array([wl.simulate(wa.X[i:i + 1], method=m, rtol=rtol, atol=atol,
                                       t_final=float(wa.T[i]), bounds=RELAXED,
                                       **extra).x_final[0] for i in range(len(ia))])
            return _err(Yb, ref)
        rb = wl.simulate(wa.X, method=m, rtol=rtol, atol=atol, **extra)
        wb = wl.subset(ia)
        wb.T, wb.t_switch = rb.t_end.copy(), rb.t_switch.copy()
        ok = (rb.n_switches == 1) & rb.caught
        ref_m = np.full_like(rb.x_final, np.nan)
        if ok.any():
            ref_m[ok] = peers.solve_ivp_run(wb.subset(np.flatnonzero(ok)), "DOP853", 1e-12,
                                            1e-12, REFERENCE_RHS)[0]
        return _err(np.where(ok[:, None], rb.x_final, np.nan), ref_m)

    def diffrax(self, wl, base, bt, ia, ref, acc, fails) -> dict:
        """diffrax rows of ``wl``: for each vector field of :data:`peers.DIFFRAX_RHS` (the
        hand-written one first: the peer at its best) and each method, the best chunk size
        (chunks up to the whole workload), steady-state time = minimum of
        :data:`DIFFRAX_REPS` runs after a warm-up call (compile time apart), then the same at
        equal accuracy."""
        from benchmarks import peers

        n = len(wl.X)
        chunks = [min(16, n)] if self.quick else sorted({min(c, n) for c in DIFFRAX_CHUNKS}
                                                        | {n})
        reps = 1 if self.quick else DIFFRAX_REPS
        out = {}
        for rhs in peers.DIFFRAX_RHS:
            if self.quick and rhs != "handwritten":
                continue
            for m, (rtol, atol) in CASES.items():
                if self.quick and (m != "RK45" or wl.key != "W1"):
                    continue
                out[f"{DIFFRAX[m]} {rhs}"] = self._diffrax_case(wl, rhs, m, rtol, atol, chunks,
                                                                reps, bt, ia, ref, acc, fails)
        return out

    def _diffrax_case(self, wl, rhs, m, rtol, atol, chunks, reps, bt, ia, ref, acc,
                      fails) -> dict:
        from benchmarks import peers

        n, solver = len(wl.X), DIFFRAX[m]
        progress(f"[bench] {wl.key}: diffrax {solver} ({rhs} RHS) rtol {rtol:g}, chunks "
                 f"{chunks}, {reps} timed runs each ...")
        p = peers.DiffraxPeer(wl, solver, rtol, atol, rhs=rhs)
        per = []
        for c in chunks:
            (Y, nf, lock), wall, cpu = p.steady(c, reps)
            per.append({"chunk": c, "wall_s": wall, "cpu_s": cpu, "first_call_s": p.compile(c),
                        "traj_per_s_core": n / max(wall, cpu), "nfev_per_traj": nf / n,
                        "lockstep_evals_per_traj": lock / n,
                        "failed": int((~np.all(np.isfinite(Y), axis=1)).sum())})
        best = max(per, key=lambda r: r["traj_per_s_core"])
        Ya, _, _ = p.run(best["chunk"], ia)
        name = f"diffrax {solver} {rhs}"
        acc[name], fails[name] = _err(Ya, ref)
        compile_s = best["first_call_s"] - best["wall_s"] * min(best["chunk"], n) / n
        out = {"rhs": rhs, "chunks": per, "best_chunk": best["chunk"], "compile_s": compile_s,
               "timed_runs": reps, "rhs_agreement": p.agreement}
        t_peer = n / best["traj_per_s_core"]
        target = acc[f"batch {m}"]

        def err_at(r, a, p=p, c=best["chunk"]):
            p.rtol, p.atol = r, a
            return _err(p.run(c, ia)[0], ref)

        hit, tried = self.equal_accuracy(rtol, atol, target, err_at)
        out["equal_accuracy"] = {"hit": hit, "tried": tried}
        eq_row = None
        if hit is not None:
            p.rtol, p.atol = hit[0], hit[1]
            (_, nfq, _), wq, cq = p.steady(best["chunk"], reps)
            eq_row = (hit, tried, max(wq, cq), nfq / n)
        p.rtol, p.atol = rtol, atol
        rhs_note = ("hand-written JAX RHS" if rhs == "handwritten"
                    else "CasADi graph replayed in jax.numpy")
        self.row(workload=wl.key, peer=f"diffrax {solver} rtol {rtol:g} ({rhs_note}; jax.vmap, "
                 f"chunk {best['chunk']}, 1 thread)", n=n, accuracy=acc[name],
                 traj_per_s=best["traj_per_s_core"], ratio=t_peer / bt[m],
                 rhs=best["nfev_per_traj"], target=f">= {TARGETS['diffrax']:g}x per core",
                 note=f"vs batch {m} on the same starts, 1 core; steady state (min of {reps} "
                      f"runs after a warm-up), compile {compile_s:.1f} s apart; lockstep "
                      f"RHS/traj {best['lockstep_evals_per_traj']:.0f}; RHS agreement "
                      f"{max(p.agreement.values()):.1e}; failed {best['failed']}/{n}")
        label = f"diffrax {solver} {rhs} (chunk {best['chunk']})"
        if eq_row is None:
            self.equal_row(wl, label, m, None, tried, n, 0, 0)
        else:
            self.equal_row(wl, label, m, eq_row[0], eq_row[1], n, eq_row[2], bt[m],
                           rhs=eq_row[3], target=f">= {TARGETS['diffrax']:g}x per core")
        return out

    # ------------------------------------------------------------ whole run
    def run(self) -> dict:
        from benchmarks import workloads

        batch.load_library()
        ncpu = batch.default_workers()
        load0 = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
        xs = batch.seeded_starts(8, SEED + 1)
        G1 = workloads.PAPER_GAINS
        progress("[bench] workloads ...")
        wls = workloads.build(self.n, self.quick)
        P = wls[0].params
        self.cost = float(np.median([batch.rhs_cost(x, P, G1, law="corrected", reps=200_000)
                                     for x in xs]))
        xv = batch.seeded_starts(1000, SEED + 2)
        self.cost_states = batch.rhs_cost_states(xv, P, G1, reps=20 if self.quick else 200)
        self.cost_lanes = batch.rhs_cost_lanes(xv, P, G1, reps=20 if self.quick else 200)
        docs = {wl.key: self.workload(wl) for wl in wls}
        # ---- scaling 1..all cores (W1 and W2, RK45)
        scal, scal_all = [], {}
        for wl in wls[:2]:
            s_ = []
            for w in range(1, ncpu + 1):
                tw, _ = _timed(lambda w=w, wl=wl: wl.simulate(method="RK45", rtol=1e-6,
                                                              atol=1e-9, workers=w),
                               0.1 if self.quick else 0.5, 3)
                s_.append({"workers": w, "traj_per_s": len(wl.X) / tw})
            for s in s_:
                s["speedup"] = s["traj_per_s"] / s_[0]["traj_per_s"]
                self.row(workload=wl.key, peer=f"scaling: batch RK45, {s['workers']} worker(s)",
                         n=len(wl.X), traj_per_s=s["traj_per_s"], ratio=s["speedup"],
                         note=f"speedup vs 1 worker (ideal {s['workers']})")
            scal_all[wl.key] = s_
        scal = scal_all["W1"]
        f = batch.casadi_rhs("corrected")
        tpy, _ = _timed(lambda: [f(0.0, x, P, G1, 0.0) for x in xs], 0.2, 50)
        startup = startup_times(self.quick)
        load1 = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
        for r in self.rows:
            for k in ("accuracy", "traj_per_s", "ratio", "rhs"):
                if k in r:
                    r[k] = _r(float(r[k]), 3 if k in ("accuracy", "rhs") else 4)
                else:
                    r[k] = ""
            r.setdefault("target", "")
            r.setdefault("note", "")
            # the report's "case" column: W1 (the workload of doc["workload"]) unprefixed
            r["name"] = r["peer"] if r["workload"] == "W1" else f"{r['workload']}: {r['peer']}"
        return {
            "date": dt.datetime.now(dt.UTC).isoformat(timespec="seconds"),
            "machine": {"cpus": ncpu, "cpu": cpu_model(), "platform": platform.platform(),
                        "python": sys.version.split()[0], "loadavg_start": load0,
                        "loadavg_end": load1, "jax": self.jax_msg},
            "quick": self.quick,
            "workload": f"W1 (rows without prefix): {docs['W1']['description']}; "
                        f"W2: {docs['W2']['description']}; W3: {docs['W3']['description']}",
            "workloads": docs,
            "rhs_cost_compiled_s": self.cost, "rhs_cost_compiled_states_s": self.cost_states,
            "rhs_cost_lanes_s": self.cost_lanes, "lanes": batch.LANES,
            "rhs_cost_casadi_python_s": tpy / len(xs), "compile_flags": batch.compile_flags(),
            "accuracy": docs["W1"]["accuracy"],
            "accuracy_failed_runs": docs["W1"]["accuracy_failed_runs"],
            "detail": {m: docs["W1"][f"batch {m}"] for m in CASES},
            "scaling": scal, "scaling_by_workload": scal_all,
            "startup": startup,
            "skipped": self.skipped,
            "table": self.rows,
            "code_hash": batch.source_hash(batch.generate_source()),
        }


def _status_short(c: dict) -> str:
    return ", ".join(f"{k} {v}" for k, v in c.items() if v)


def run(n: int = 1000, n_ref: int = 50, n_acc: int = 20, quick: bool = False) -> dict:
    """One benchmark run; the JSON document."""
    return Bench(n, n_ref, n_acc, quick).run()


def table_text(doc: dict) -> str:
    cols = [("workload", 4), ("peer", 70), ("n", 6), ("accuracy", 10), ("traj_per_s", 11),
            ("ratio", 9), ("rhs", 8), ("target", 18)]
    head = "".join(f"{(c if c != 'traj_per_s' else 'traj/s/core'):<{w}}" for c, w in cols)
    lines = [head, "-" * len(head)]
    last = None
    for r in doc["table"]:
        if last is not None and r["workload"] != last:
            lines.append("")
        last = r["workload"]
        lines.append("".join(f"{str(r.get(c, '')):<{w}}" for c, w in cols))
        if r.get("note"):
            lines.append("        " + r["note"])
    lines.append("\nratio = peer time per trajectory / batch time per trajectory, 1 core each, "
                 "same starts and spans, batch with the same method and tolerance; rhs = RHS "
                 "evaluations per trajectory; accuracy = max |x - x_ref| / (1 + |x_ref|)")
    for k, w in doc["workloads"].items():
        lines.append(f"{k}: {w['description']}" + (f" [{w['source']}]" if w.get("source") else "")
                     + (f"; {w['kept']}" if w.get("kept") else ""))
    lines.append("start-up (subprocess wall time, warm; python -m analysis <command>): "
                 + "; ".join(
        f"{k}: {v['wall_s']:.2f} s" if "wall_s" in v else f"{k}: skipped ({v['skipped']})"
        for k, v in doc["startup"].items()))
    for s in doc["skipped"]:
        lines.append(f"skipped: {s}")
    m = doc["machine"]
    lines.append(f"\n{doc['date']}, {m['cpus']} cores ({m['cpu']}), load average "
                 f"{m['loadavg_start'][0]:.2f} -> {m['loadavg_end'][0]:.2f}; compiled RHS "
                 f"{doc['rhs_cost_compiled_s'] * 1e9:.0f} ns (lanes: "
                 f"{doc['rhs_cost_lanes_s'] * 1e9:.0f} ns per trajectory), CasADi RHS from Python "
                 f"{doc['rhs_cost_casadi_python_s'] * 1e6:.1f} us; {m['jax']}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="starts of the batch workloads")
    ap.add_argument("--n-ref", type=int, default=50, help="starts of the serial peers")
    ap.add_argument("--n-acc", type=int, default=20, help="starts of the accuracy check")
    ap.add_argument("--quick", action="store_true", help="tiny sizes (smoke test, < 1 min)")
    ap.add_argument("--out", default=str(RESULTS / "latest.json"))
    ap.add_argument("--no-sos", action="store_true",
                    help="skip the SOS certificate sizes and solve times")
    ap.add_argument("--no-cold", action="store_true",
                    help="skip the cold first make report / make test of a fresh clone "
                         "(benchmarks.cold; about 10-30 min; never run with --quick)")
    a = ap.parse_args(argv)
    if a.quick:
        a.n, a.n_ref, a.n_acc = min(a.n, 40), min(a.n_ref, 4), min(a.n_acc, 3)
    if a.n < 1 or a.n_ref < 1 or a.n_acc < 1 or a.n_ref > a.n or a.n_acc > a.n:
        print("error: --n, --n-ref, --n-acc must be >= 1 and n-ref, n-acc <= n", file=sys.stderr)
        return 2
    doc = run(a.n, a.n_ref, a.n_acc, a.quick)
    if not a.no_sos:
        print("[bench] SOS certificates of the catch (solved afresh) ...", file=sys.stderr)
        doc["sos"] = sos_rows(a.quick)
    if not (a.no_cold or a.quick):
        doc["cold"] = cold.cold_run(ROOT)
    out = Path(a.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(to_jsonable(doc), indent=1))
    print(table_text(doc))
    if "sos" in doc:
        print("\nSOS certificates of the catch (Clarabel bisection + rigorous exact check):")
        print(sos_text(doc["sos"]))
    if "cold" in doc:
        print("\n" + "\n".join(cold.cold_text(doc["cold"])))
    print(f"\nwritten {out}")
    return 0

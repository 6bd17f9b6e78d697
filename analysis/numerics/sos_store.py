"""SOS level certificates kept as data: written once, checked exactly on every load.

A certificate found by :func:`analysis.numerics.sos_level.grid_level` is a list of block
values (the Gram matrices of ``sigma_0``, ``L``, ``sigma_i`` and the free multipliers
``mu_j``, as the rigorous check took them: doubles, i.e. exact dyadic rationals, which JSON
round-trips exactly) and the exact rational level.  :func:`record` turns it into a JSON
document together with the *fingerprint* of the problem it certifies (:func:`digest`: a
SHA-256 of the program's exact data -- variables, ``vdot``, ``V``, margin, constraints,
degrees, bases, symmetries -- and of the search settings that choose the level), plus a
readable ``about`` section the caller fills (model, parameters, design, settings).

:func:`load_level` finds a stored document whose fingerprint equals the current
problem's and re-runs the exact part of the rigorous check on it
(:func:`analysis.numerics.sos_verify.exact_check` with the stored values: exact rational
projection onto the coefficient identity of the *current* data and exact ``L D L^T``).  No
solver runs; a document that does not pass (tampered values, a level above what its values
prove) is rejected and the caller searches.  The level a stored certificate gives is the
same on every machine: it is the stored rational, and the check is exact arithmetic.
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from fractions import Fraction
from pathlib import Path
from typing import Any

import numpy as np

from analysis.numerics import sos_program as _sos
from analysis.numerics import sos_verify
from analysis.numerics.sos import LevelCertificate

FORMAT = 1
"""Version of the document layout (a document of another version is ignored)."""


def _frac(c: Any) -> Fraction:
    return Fraction(c) if isinstance(c, (int, float, Fraction)) else Fraction(str(c))


def _poly(p: dict) -> list:
    return sorted([list(m), str(_frac(c))] for m, c in p.items())


def digest(problem: _sos.LevelProblem, search: dict[str, Any]) -> str:
    """SHA-256 (hex) of ``problem``'s exact data and the ``search`` settings: two problems
    with the same digest have the same program and the same level search."""
    ex = problem.exact or {}
    data = {
        "variables": list(problem.variables),
        "vdot": _poly(ex.get("vdot", problem.vdot)), "V": _poly(ex.get("V", problem.V)),
        "margin": _poly(problem.margin),
        "inequalities": [_poly(g) for g in ex.get("inequalities", problem.inequalities)],
        "equalities": [_poly(h) for h in ex.get("equalities", problem.equalities)],
        "degree": problem.degree, "multiplier_degree": problem.multiplier_degree,
        "basis0": problem.basis0, "basis0_blocks": problem.basis0_blocks,
        "parity_groups": problem.parity_groups, "multiplier_caps": problem.multiplier_caps,
        "search": search}
    text = json.dumps(data, sort_keys=True, default=list, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


def _summary(ver: sos_verify.Verification) -> dict[str, Any]:
    return {"rho": ver.rho, "ok": ver.ok, "rejection": ver.rejection, "reason": ver.reason,
            "tries": ver.tries, "seconds": ver.seconds}


def record(problem: _sos.LevelProblem, lev: LevelCertificate, search: dict[str, Any],
           about: dict[str, Any]) -> dict[str, Any]:
    """The JSON document of a certified ``lev`` of ``problem`` (``ValueError`` if it is not
    certified or its values were not kept)."""
    ver = lev.verification
    if not lev.certified or ver is None or not ver.ok or ver.values is None:
        raise ValueError(f"{problem.description}: no certified level with its values to store")
    prog = _sos.CompiledLevel(problem)
    bases = {b.name: [list(m) for m in b.basis] for b in prog.blocks + prog.L_ones}
    return {
        "format": FORMAT, "digest": digest(problem, search), "description": problem.description,
        "about": about, "search": search,
        "rho_exact": ver.rho_exact, "rho": ver.rho, "adjustable": sorted(ver.adjustable),
        "bases": bases, "values": ver.values,
        "search_record": {
            "rho_numerical": lev.rho_numerical, "rho_upper": lev.rho_upper,
            "rho_cap": lev.rho_cap, "capped": lev.capped, "n_solves": len(lev.history),
            "seconds": lev.seconds, "attempts": [_summary(a) for a in lev.attempts],
            "environment": lev.environment,
            "cross": None if lev.cross is None else {
                "status": lev.cross.status, "accepted": lev.cross.accepted}},
    }


def write(folder: Path, name: str, doc: dict[str, Any]) -> Path:
    """``doc`` written atomically to ``folder / f"{name}-{digest[:16]}.json"``."""
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}-{doc['digest'][:16]}.json"
    tmp = path.with_suffix(f".{os.getpid()}.tmp")
    tmp.write_text(json.dumps(doc, indent=None, separators=(",", ":")) + "\n")
    tmp.replace(path)
    return path


def find(folder: Path, key: str) -> tuple[Path, dict[str, Any]] | None:
    """The stored document with fingerprint ``key`` in ``folder`` (``None`` if none; files
    that do not parse or have another format are skipped)."""
    if not folder.is_dir():
        return None
    for path in sorted(folder.glob(f"*-{key[:16]}.json")):
        try:
            doc = json.loads(path.read_text())
        except (OSError, ValueError):
            continue
        if isinstance(doc, dict) and doc.get("format") == FORMAT and doc.get("digest") == key:
            return path, doc
    return None


def check(problem: _sos.LevelProblem | _sos.CompiledLevel,
          doc: dict[str, Any]) -> sos_verify.Verification:
    """The exact check of ``doc``'s values against ``problem`` (or its compiled program) at
    ``doc``'s level, with no solver: the stored bases must be the compiled program's, every
    block must have a value, and :func:`~analysis.numerics.sos_verify.exact_check` must
    pass."""
    t0 = time.perf_counter()
    rho = Fraction(doc["rho_exact"])
    prog = problem if isinstance(problem, _sos.CompiledLevel) else _sos.CompiledLevel(problem)

    def fail(reason: str) -> sos_verify.Verification:
        return sos_verify.Verification(float(rho), str(rho), False, reason=reason,
                                       seconds=time.perf_counter() - t0,
                                       interior_status="stored", solver="none (stored)",
                                       rejection="exact-check-failed")

    blocks = prog.blocks + prog.L_ones
    bases = {b.name: [list(m) for m in b.basis] for b in blocks}
    if doc.get("bases") != bases:
        return fail("the stored certificate's monomial bases are not the program's")
    vals = doc.get("values") or {}
    override: dict[str, np.ndarray] = {}
    for b in blocks:
        if not b.size:
            continue
        if b.name not in vals:
            return fail(f"the stored certificate has no value for block {b.name}")
        v = np.asarray(vals[b.name], float)
        if v.shape != tuple(b.var.shape) or not np.all(np.isfinite(v)):
            return fail(f"the stored value of block {b.name} has shape {v.shape}, expected "
                        f"{tuple(b.var.shape)} (finite)")
        override[b.name] = v
    ver = sos_verify.exact_check(prog, rho, gram_override=override,
                                 adjustable=set(doc.get("adjustable", [])))
    ver.seconds = time.perf_counter() - t0
    ver.interior_status, ver.solver = "stored", "none (stored)"
    ver.rejection = sos_verify.rejection_kind("optimal", 0.0, ver.ok)
    if ver.ok:
        ver.values = {k: vals[k] for k in override}
    return ver


def level_from(doc: dict[str, Any], ver: sos_verify.Verification, path: Path,
               n_monomials: int, gram_sizes: dict[str, int],
               description: str) -> LevelCertificate:
    """The :class:`~analysis.numerics.sos.LevelCertificate` of a stored document that
    passed :func:`check` (``ver``): its level, the search's record as stored, and
    :attr:`~analysis.numerics.sos.LevelCertificate.stored` naming the file."""
    sr = doc.get("search_record", {})
    attempts = []
    for a in sr.get("attempts", []):
        if a.get("ok"):
            continue
        attempts.append(sos_verify.Verification(
            float(a["rho"]), str(a["rho"]), False, reason=a.get("reason", ""),
            rejection=a.get("rejection", ""), tries=a.get("tries", []),
            seconds=float(a.get("seconds", 0.0))))
    attempts.append(ver)
    return LevelCertificate(
        ver.rho, True, float(sr.get("rho_numerical", ver.rho)),
        float(sr.get("rho_upper", ver.rho)), float(sr.get("rho_cap", 1.0)),
        bool(sr.get("capped", False)), None, None, ver, attempts, "", [], n_monomials,
        gram_sizes, ver.seconds, description, stored=str(path.name))


def load_level(problem: _sos.LevelProblem, search: dict[str, Any],
               folders: list[Path]) -> tuple[LevelCertificate | None, str]:
    """A stored certificate of ``problem`` from the first of ``folders`` that holds one
    whose fingerprint matches and passes :func:`check`; ``(None, why)`` if there is none."""
    key = digest(problem, search)
    why = "no stored certificate matches the problem's fingerprint"
    for folder in folders:
        hit = find(folder, key)
        if hit is None:
            continue
        path, doc = hit
        prog = _sos.CompiledLevel(problem)
        ver = check(prog, doc)
        if not ver.ok:
            why = f"the stored certificate {path.name} failed the exact check: {ver.reason}"
            continue
        return level_from(doc, ver, path, prog.n_monomials, prog.gram_sizes,
                          problem.description), ""
    return None, why

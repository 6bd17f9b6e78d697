"""A short fingerprint of a report's verdicts and key numbers (``results.json`` ``fingerprint``).

Two machines' reports are the same at a glance when their ``digest`` is: it hashes every
statement's verdict (once per ``(id, law)``, as :func:`reports.summary.statements`
counts them) and the :data:`KEY_NUMBERS` (certified levels, switch levels, the tuned
design and its scores), the numbers rounded to :data:`SIGNIFICANT` significant digits
(last-bit differences of a BLAS kernel do not change a digest; a different grid level,
gain or success count does).  It works on the JSON claim records, so it can be computed
again from any ``results.json`` (:func:`of_results`).
"""

from __future__ import annotations

import hashlib
import json
import math
from typing import Any

SIGNIFICANT = 6
"""Numbers enter the digest rounded to this many significant digits."""
KEY_NUMBERS: tuple[tuple[str, str, str], ...] = (
    ("forward certified level", "roa.catch_region", "rho_certified"),
    ("coupled certified level", "roa.catch_region", "coupled.rho_certified"),
    ("hybrid rho_in", "roa.hybrid.section4", "rho_in"),
    ("tuned gains", "sweep.tuned_hybrid", "tuned_gains"),
    ("tuned rho_in", "sweep.tuned_hybrid", "rho_in"),
    ("tuned held-out success", "sweep.tuned_hybrid", "validation_success_within_torque_bound"),
    ("tuned robust success", "sweep.tuned_hybrid", "robust.tuned.robust_success"),
)
"""``(name, claim id, dotted path in its numbers)`` of the key numbers (absent ones are
``None``)."""


def rounded(v: Any, digits: int = SIGNIFICANT) -> Any:
    """``v`` with every float rounded to ``digits`` significant digits (recursively)."""
    if isinstance(v, bool) or v is None or isinstance(v, (int, str)):
        return v
    if isinstance(v, float):
        if not math.isfinite(v) or v == 0.0:
            return v
        return float(f"{v:.{digits - 1}e}")
    if isinstance(v, dict):
        return {str(k): rounded(x, digits) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [rounded(x, digits) for x in v]
    return str(v)


def _path(numbers: dict[str, Any], path: str) -> Any:
    cur: Any = numbers
    for part in path.split("."):
        if not isinstance(cur, dict) or part not in cur:
            return None
        cur = cur[part]
    return cur


def fingerprint(claims: list[dict[str, Any]]) -> dict[str, Any]:
    """The fingerprint of JSON claim records (``ClaimResult.to_json()``).

    Returns
    -------
    dict
        ``digest`` (16 hex digits of SHA-256 over ``verdicts`` and ``key_numbers``),
        ``verdicts`` (``"id [law]" -> verdict``, one per statement), ``counts`` per verdict,
        ``key_numbers`` (rounded), ``rule`` (what the digest covers).
    """
    verdicts: dict[str, str] = {}
    first: dict[str, dict[str, Any]] = {}
    for c in claims:
        key = c["id"] + (f" [{c['law']}]" if c.get("law") else "")
        verdicts.setdefault(key, c["verdict"])
        first.setdefault(c["id"], c)
    counts: dict[str, int] = {}
    for v in verdicts.values():
        counts[v] = counts.get(v, 0) + 1
    keys = {name: rounded(_path(first[cid]["numbers"], path)) if cid in first else None
            for name, cid, path in KEY_NUMBERS}
    body = json.dumps({"verdicts": verdicts, "key_numbers": keys}, sort_keys=True)
    return {"digest": hashlib.sha256(body.encode()).hexdigest()[:16],
            "counts": dict(sorted(counts.items())), "key_numbers": keys, "verdicts": verdicts,
            "rule": (f"SHA-256 of every statement's verdict (once per id and law) and the key "
                     f"numbers, floats rounded to {SIGNIFICANT} significant digits")}


def of_results(doc: dict[str, Any]) -> dict[str, Any]:
    """The fingerprint of a ``results.json`` document (recomputed from its claims)."""
    if not isinstance(doc, dict) or not isinstance(doc.get("claims"), list):
        raise ValueError("results.json: expected a document with a 'claims' list (written by "
                         "python -m analysis report)")
    return fingerprint(doc["claims"])


def differences(a: dict[str, Any], b: dict[str, Any]) -> list[str]:
    """What differs between two fingerprints, one line per verdict or key number."""
    out = []
    for k in dict.fromkeys([*a["verdicts"], *b["verdicts"]]):
        va, vb = a["verdicts"].get(k), b["verdicts"].get(k)
        if va != vb:
            out.append(f"{k}: {va} vs {vb}")
    for k in dict.fromkeys([*a["key_numbers"], *b["key_numbers"]]):
        va, vb = a["key_numbers"].get(k), b["key_numbers"].get(k)
        if va != vb:
            out.append(f"{k}: {va} vs {vb}")
    return out

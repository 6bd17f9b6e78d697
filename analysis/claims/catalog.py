"""Every topic's claims, imported so that the registry is complete.

Command modules import only their own topic (fast start); code that needs the whole
registry (the report's overview, the coverage test) imports this module.
"""

from __future__ import annotations

from analysis.claims import audit, floquet, lqr, lyapunov, roa, simulate, sweep  # noqa: F401
from analysis.claims.prose import abstract as prose  # noqa: F401  (they register their claims)
from analysis.claims.registry import REGISTRY, Claim

TOPIC_MODULES = (audit, simulate, lyapunov, lqr, roa, floquet, sweep, prose)


def all_claims() -> list[Claim]:
    """Every registered claim, in registration order."""
    return list(REGISTRY.values())

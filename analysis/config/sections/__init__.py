"""Settings of the optional config sections: one frozen dataclass per ``[section]``.

Each dataclass (a subclass of :class:`SectionSettings`) is the only place where the
defaults of its section live: :data:`analysis.config.OPTIONAL_SECTIONS` is derived from
:data:`SECTION_CLASSES`, the loader checks types against the defaults and builds every
section's settings at load time (full and quick mode) so that a broken rule is reported
before any work starts, and ``config.settings(name, quick)`` hands a study its
validated settings (quick-mode presets are ``quick_*`` fields of the same dataclass).

A topic adds a section by defining its class in a module of this package and listing
it in :data:`SECTION_CLASSES`.
"""

from __future__ import annotations

from analysis.config.sections.audit import AuditSettings
from analysis.config.sections.base import SectionSettings
from analysis.config.sections.floquet import FloquetSettings
from analysis.config.sections.hybrid import HybridSettings
from analysis.config.sections.lqr import LQRSettings
from analysis.config.sections.lyapunov import LyapunovSettings
from analysis.config.sections.roa import ROASettings
from analysis.config.sections.simulate import SimulationSettings, WheelSettings
from analysis.config.sections.sweep import SweepSettings

SECTION_CLASSES: dict[str, type[SectionSettings]] = {
    cls.SECTION: cls
    for cls in (AuditSettings, LyapunovSettings, LQRSettings, ROASettings, HybridSettings,
                WheelSettings, SimulationSettings, FloquetSettings, SweepSettings)
}
"""Section name -> its settings class, in the order of the config reference."""

__all__ = ["SECTION_CLASSES", "SectionSettings", "AuditSettings", "LyapunovSettings",
           "LQRSettings", "ROASettings", "HybridSettings", "WheelSettings",
           "SimulationSettings", "FloquetSettings", "SweepSettings"]

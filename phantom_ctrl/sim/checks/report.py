"""What the checks before the first period saw: one finding per check, and their report."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

__all__ = ["Finding", "PreflightReport"]


@dataclass(frozen=True)
class Finding:
    """The outcome of one check.

    Attributes:
        check: What was checked, e.g. ``"start posture"``, ``"plant step"``, ``"observer ndob"``.
        level: ``"ok"``, ``"warning"`` (printed, the run goes on) or ``"error"`` (refused).
        ratio: How far from failing, as the factor to its limit (≥ 1 passes; inf: it cannot
            fail, e.g. an implicit discretisation).
        message: One line naming the numbers (with units), and for a warning or an error the
            cause and the remedy.
    """

    check: str
    level: Literal["ok", "warning", "error"]
    ratio: float
    message: str


@dataclass(frozen=True)
class PreflightReport:
    """Every finding of the checks before the first period, in the order they ran."""

    findings: tuple[Finding, ...] = ()

    @property
    def warnings(self) -> list[str]:
        """The warning lines (without the ``warning:`` prefix)."""
        return [f.message for f in self.findings if f.level == "warning"]

    def closest(self) -> Finding | None:
        """The finding closest to failing (smallest finite ratio), or None."""
        finite = [f for f in self.findings if math.isfinite(f.ratio)]
        return min(finite, key=lambda f: f.ratio) if finite else None

    def divergence_note(self) -> str:
        """What a divergence reports: the check closest to failing, then the others' factors."""
        f = self.closest()
        if f is None:
            return "the checks before the first period found nothing close to failing"
        others = ", ".join(f"{g.check} ×{g.ratio:.3g}" for g in self.findings
                           if g is not f and math.isfinite(g.ratio))
        tail = f" (the others: {others})" if others else ""
        return (f"the check closest to failing before the first period was the {f.check} "
                f"(×{f.ratio:.3g} from its limit): {f.message}{tail}")

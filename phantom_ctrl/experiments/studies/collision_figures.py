"""The collision experiment's figures and table: the threshold sweep, delays, the report.

Every detector of the result (``observer``: the observer's residual alone; ``separated``:
τ̂_ext = τ̂ − NN; ``std_scaled``: τ̂_ext against thresholds scaled by the network's std) is
in the threshold sweep. The sweep is drawn in threshold order, detection rate and false
alarms each against the threshold multiplier, so it reads as two curves rather than a path
that loops over itself in the (false alarms, detection) plane; the operating point (the
smallest multiplier with zero false alarms on free motion) is marked. A detector without
such a point has no delays: it is left out of the delay figure, which says so, and the
report gives it one line saying why.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = ["plot_roc", "plot_delay", "table", "detector_label"]


def detector_label(name: str, observer: str = "ndob") -> str:
    """A detector's name in the figures: ``separated`` → ``NDOB − NN``."""
    from phantom_ctrl.viz.plots import display_name

    who = display_name(observer)
    return {"observer": f"{who} alone", "separated": f"{who} − NN",
            "std_scaled": f"{who} − NN, threshold × σ"}.get(name, name)


def _operating(m: dict) -> float | None:
    return m.get("threshold_multiplier") if m.get("zero_false_alarm") else None


def plot_roc(result: Any) -> Any:
    """Detection rate [%] and false alarms [1/min] against the threshold multiplier.

    One line per detector in its palette colour, in threshold order; a ring marks each
    detector's operating point (first multiplier with zero false alarms).
    """
    from phantom_ctrl.viz.palette import color
    from phantom_ctrl.viz.plots import pyplot

    plt = pyplot()
    observer = getattr(result.params, "observer", "ndob")
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 5.6), sharex=True)
    for k, (name, pts) in enumerate(result.roc.items()):
        pts = sorted(pts)  # threshold order
        m = np.array([p[0] for p in pts])
        fa, rate = np.array([p[1] for p in pts]), 100 * np.array([p[2] for p in pts])
        op = _operating(result.metrics.get(name, {}))
        label = detector_label(name, observer) + ("" if op is not None else
                                                  " (no threshold with 0 false alarms)")
        style = {"color": color(name), "marker": "os^D"[k % 4], "ms": 4, "lw": 1.3}
        top.plot(m, rate, label=label, **style)
        bottom.plot(m, fa, **style)
        if op is not None:
            i = int(np.argmin(np.abs(m - op)))
            for ax, y in ((top, rate[i]), (bottom, fa[i])):
                ax.plot(m[i], y, "o", ms=11, mfc="none", mec=color(name), mew=1.6)
            top.annotate(f"×{op:g}: {rate[i]:.0f} %", (m[i], rate[i]), xytext=(6, 6),
                         textcoords="offset points", fontsize=7, color=color(name))
    top.plot([], [], "o", ms=9, mfc="none", mec="0.3", label="operating point (0 false alarms)")
    top.set_ylabel("contacts detected [%]")
    bottom.set_ylabel("false alarms [1/min]\n(free motion)")
    bottom.set_xlabel("threshold multiplier [-] (× the largest contact-free residual)")
    top.set_title("Threshold sweep of the collision detectors", fontsize=10)
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    top.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def plot_delay(result: Any) -> Any:
    """Median detection delay [ms] vs peak force [N] at zero false alarms, per detector.

    Detectors without an operating point (no delays) are not drawn; a note names them.
    """
    from phantom_ctrl.viz.palette import color
    from phantom_ctrl.viz.plots import log_ticks, pyplot

    plt = pyplot()
    observer = getattr(result.params, "observer", "ndob")
    fig, ax = plt.subplots(figsize=(6.4, 3.8))
    forces: set[float] = set()
    missing = []
    for k, (name, m) in enumerate(result.metrics.items()):
        levels = m.get("levels", {})
        pairs = [(float(key.split()[0]), v["median_delay_ms"]) for key, v in levels.items()
                 if v["median_delay_ms"] is not None]
        if not pairs:
            missing.append(detector_label(name, observer))
            continue
        P, d = zip(*pairs, strict=True)
        forces.update(P)
        ax.plot(P, d, marker="os^D"[k % 4], color=color(name), lw=1.3,
                label=detector_label(name, observer))
    if forces:
        log_ticks(ax, sorted(forces))
    ax.set_xlabel("peak contact force [N]")
    ax.set_ylabel("median detection delay [ms]")
    ax.set_title("Detection delay at zero false alarms", fontsize=10)
    ax.grid(alpha=0.3)
    if missing:
        ax.text(0.0, -0.22, "not drawn (no threshold of the sweep had zero false alarms): "
                + ", ".join(missing), transform=ax.transAxes, fontsize=7, va="top")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def _pct(x: float | None) -> str:
    return "-" if x is None else f"{100 * x:.0f} %"


def _by_link(by: dict | None) -> str:
    return "-" if not by else ", ".join(f"{k}: {_pct(v)}" for k, v in by.items())


def _other_rules(m: dict) -> str:
    """The isolation accuracy of the rules not in use (scored on the same alarms)."""
    rules = m.get("isolation_by_rule", {})
    other = [f"{k} {_pct(v['accuracy'])} (by link {_by_link(v['by_link'])})"
             for k, v in rules.items() if k != m.get("isolation_rule")]
    return "" if not other else "; other rule: " + ", ".join(other)


def _unscored(name: str, m: dict, roc: list) -> str:
    """Why a detector has no rows: the fewest false alarms of its sweep, and where."""
    if not roc:
        return "no threshold of the sweep had zero false alarms on free motion"
    m_best, fa_best = min(((p[0], p[1]) for p in roc), key=lambda p: (p[1], p[0]))
    span = f"×{min(p[0] for p in roc):g}–×{max(p[0] for p in roc):g}"
    return (f"no threshold of the sweep ({span}) had zero false alarms on free motion "
            f"(fewest: {fa_best:.1f} /min at ×{m_best:g}): not scored")


def table(result: Any) -> str:
    """Markdown: per detector and force level, rate [%] and median / p95 delay [ms].

    A detector without an operating point has one row saying so (and why), so every
    detector of the figures has its place in the report.
    """
    rows = ["| detector | peak force | detected [%] | median delay [ms] | p95 delay [ms] | "
            "missed: masked / weak |", "|---|---|---|---|---|---|"]
    roc = getattr(result, "roc", {}) or {}
    for name, m in result.metrics.items():
        levels = m.get("levels", {})
        if not levels:
            rows.append(f"| {name} | – | {_unscored(name, m, roc.get(name, []))} | | | |")
        for lv, v in levels.items():
            med = "-" if v["median_delay_ms"] is None else f"{v['median_delay_ms']:.0f}"
            p95 = "-" if v["p95_delay_ms"] is None else f"{v['p95_delay_ms']:.0f}"
            rows.append(f"| {name} | {lv} | {100 * v['detection_rate']:.0f} | {med} | {p95} | "
                        f"{v['missed_masked']} / {v['missed_weak']} |")
    lines = ["\n".join(rows), ""]
    for name, m in result.metrics.items():
        if not m.get("zero_false_alarm"):
            lines.append(f"- {name}: {_unscored(name, m, roc.get(name, []))}")
            continue
        s = m.get("smallest_force_95pct_N")
        lines.append(f"- {name}: smallest force detected >= 95 % at 0 false alarms/min: "
                     f"{'none' if s is None else f'{s:g} N'}; isolation accuracy: "
                     f"{_pct(m.get('isolation_accuracy'))} of the detected contacts, "
                     f"{_pct(m.get('isolation_accuracy_isolable'))} of the isolable ones "
                     f"({_pct(m.get('isolable_fraction'))} of those detected; by link "
                     f"{_by_link(m.get('isolation_by_link'))}; rule "
                     f"{m.get('isolation_rule', '-')}{_other_rules(m)}); false alarms "
                     f"in the contact run: {m.get('false_alarms_per_min_contact_run', '-')} /min")
    for k, v in result.reaction.items():
        lines.append(f"- reaction {k}: {v if v is None else round(v, 3)}")
    low = result.lowering
    if low:
        lines.append(f"- contact torques lowered on the {low['lowering']} configuration: error vs "
                     f"J_site(q_true) median {low['median_pct']:.1f} %, max {low['max_pct']:.1f} % "
                     "of each contact's peak torque")
    return "\n".join(lines)

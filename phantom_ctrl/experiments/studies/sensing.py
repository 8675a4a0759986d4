"""Separation under realistic sensing: from ideal to the device's sensors to 10× coarser.

The framework (:mod:`phantom_ctrl.experiments.paper.framework`) is run at several sensing levels,
each end to end (training data collected and tested with that level's sensors):

* ``ideal``: the exact state and torque (no ``sensors:`` section);
* ``realistic``: the base config's ``sensors:`` section (the shipped
  ``configs/framework_realistic.yaml`` values for the PHANToM);
* ``10× coarser``: every term 10× worse at once (encoder quantum and torque noise × 10,
  velocity cutoff ÷ 10, delay × 10);
* one term at a time 10× worse, the others realistic, so the table shows which term breaks
  the separation first.

Reported per level: the separation NRMSE per joint on both test sets and the NDOB alone.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field

from phantom_ctrl.errors import ConfigError, DivergenceError
from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.learning.separation import SeparationMetrics
from phantom_ctrl.sensors import SensorsCfg
from phantom_ctrl.sim.config import SimConfig
from phantom_ctrl.viz.plots import save_figure

__all__ = ["Params", "SensingResult", "levels", "run", "write", "metrics_table", "plot"]

#: The single-term levels: the config key made coarser, and how (× factor or ÷ factor).
TERMS = {
    "encoder": ("encoder_resolution", "times"),
    "velocity filter": ("velocity_cutoff", "divide"),
    "delay": ("delay", "times"),
    "torque noise": ("torque_noise", "times"),
}


class Params(fw.Params):
    """Framework parameters plus the coarsening factor and whether to vary terms singly."""

    factor: float = Field(10.0, gt=1)
    single_terms: bool = True


@dataclass(frozen=True)
class SensingResult:
    """Per sensing level (in table order): its sensors section and the framework's metrics."""

    sensors: dict[str, SensorsCfg | None]
    metrics: dict[str, dict[str, SeparationMetrics]]
    train_seconds: dict[str, float]
    diverged: dict[str, str]  # level → the divergence message (no metrics for it)


def _scaled(cfg: SensorsCfg, key: str, how: str, factor: float) -> Any:
    value = getattr(cfg, key)
    if value is None:  # an unfiltered velocity has nothing to make coarser
        return None
    if key == "delay":
        return max(1, int(round(value * factor)))
    if how == "divide":
        return value / factor
    return [x * factor for x in value] if isinstance(value, list) else value * factor


def levels(sensors: SensorsCfg, factor: float, single_terms: bool) -> dict[str, SensorsCfg | None]:
    """The sensing levels of the table, by name (see the module docstring)."""
    out: dict[str, SensorsCfg | None] = {"ideal": None, "realistic": sensors}
    all_keys = {key: _scaled(sensors, key, how, factor) for key, how in TERMS.values()}
    out[f"{factor:g}× coarser"] = sensors.model_copy(update=all_keys)
    if single_terms:
        for name, (key, how) in TERMS.items():
            out[f"{name} {'÷' if how == 'divide' else '×'} {factor:g}"] = sensors.model_copy(
                update={key: all_keys[key]})
    return out


def run(params: Params, base: SimConfig, progress: bool = False) -> SensingResult:
    """Run the framework at every sensing level (the base config must have ``sensors:``)."""
    if base.sensors is None:
        raise ConfigError("base.sensors: the sensing experiment needs the realistic sensors "
                          "section (see configs/framework_realistic.yaml)")
    table = levels(base.sensors, params.factor, params.single_terms)
    metrics, seconds, diverged = {}, {}, {}
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=len(table), unit="level", desc="sensing levels", leave=False,
                   disable=None)
    for name, sensors in table.items():
        level = base.model_copy(update={"sensors": sensors})
        try:
            r = fw.run(fw.Params(**params.model_dump(exclude={"factor", "single_terms"})), level)
        except DivergenceError as exc:  # the closed loop itself is unstable at this level
            diverged[name] = str(exc)
        else:
            metrics[name], seconds[name] = r.metrics, r.train_seconds
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    if not metrics:
        raise DivergenceError("every sensing level diverged", 0.0)
    return SensingResult(table, metrics, seconds, diverged)


def _describe(cfg: SensorsCfg | None) -> str:
    if cfg is None:
        return "exact"
    cutoff = "none" if cfg.velocity_cutoff is None else f"{cfg.velocity_cutoff:g} Hz"
    return (f"Δq {np.max(cfg.encoder_resolution):.2g} rad, f_c {cutoff}, "
            f"delay {cfg.delay}, σ_τ {np.max(cfg.torque_noise):.2g} N·m")


def breaks_first(result: SensingResult) -> list[str]:
    """The single terms that break the separation first when made coarser alone.

    Those whose coarsening makes the closed loop diverge; if none does, the one that raises
    the worst-joint separation NRMSE most. Empty without single-term levels.
    """
    singles = [name for name in result.sensors
               if name.split(" ×")[0].split(" ÷")[0] in TERMS]
    broken = [name for name in singles if name in result.diverged]
    if broken or not singles:
        return broken

    def worst(name: str) -> float:
        return max(float(np.nanmax(m.nrmse)) for m in result.metrics[name].values())

    return [max(singles, key=worst)]


def metrics_table(result: SensingResult) -> str:
    """Markdown: per level, the sensors and NRMSE per joint (NN and NDOB alone) per test set."""
    tests = list(next(iter(result.metrics.values())))
    head = "| sensing | sensors | " + " | ".join(
        f"{t}: NN j1/j2/j3 [%] | {t}: NDOB alone [%]" for t in tests) + " |"
    rows = [head, "|" + "---|" * (2 + 2 * len(tests))]
    for name, cfg in result.sensors.items():
        if name in result.diverged:
            rows.append(f"| {name} | {_describe(cfg)} | the closed loop diverged: "
                        f"{result.diverged[name]} |" + " |" * (2 * len(tests) - 1))
            continue
        per_test = result.metrics[name]
        cells = []
        for t in tests:
            m = per_test[t]
            cells.append(" / ".join(f"{100 * x:.1f}" for x in m.nrmse))
            cells.append(" / ".join(f"{100 * x:.1f}" for x in m.baseline_nrmse))
        rows.append(f"| {name} | {_describe(cfg)} | " + " | ".join(cells) + " |")
    first = breaks_first(result)
    if first and first[0] in result.diverged:
        rows.append("\nBreaks first (made coarser alone, the closed loop diverges): **"
                    + "**, **".join(first) + "**.")
    elif first:
        rows.append(f"\nBreaks first (made coarser alone, the largest worst-joint NRMSE): "
                    f"**{first[0]}**.")
    return "\n".join(rows)


def plot(result: SensingResult) -> Any:
    """Bar chart: worst-joint separation NRMSE [%] per level and test set, NDOB alone dashed.

    Every level of the table has its place on the x axis; a level whose closed loop diverged
    has no bars but a "diverged" mark there. The bars are the fNN's colour (one test set
    solid, the other hatched), the NDOB alone its grey.
    """
    from phantom_ctrl.viz.palette import color, shades
    from phantom_ctrl.viz.plots import pyplot

    plt = pyplot()
    names = list(result.sensors)
    scored = [n for n in names if n in result.metrics]
    tests = list(result.metrics[scored[0]])
    fig, ax = plt.subplots(figsize=(8, 3.8))
    width = 0.8 / len(tests)
    x = np.arange(len(names))
    faces = [color("fnn")] + shades("fnn", 3)[:1] * max(0, len(tests) - 1)
    tallest = 0.0
    for j, t in enumerate(tests):
        nn = [100 * float(np.nanmax(result.metrics[n][t].nrmse)) if n in result.metrics
              else np.nan for n in names]
        tallest = max(tallest, float(np.nanmax(nn)))
        ax.bar(x + j * width, nn, width, color=faces[j], edgecolor=color("fnn"),
               hatch="//" if j else None, label=f"{t.replace('_', ' ')} test: NDOB − NN")
    base = [100 * float(np.nanmax(result.metrics[scored[0]][t].baseline_nrmse)) for t in tests]
    ax.axhline(max(base), color=color("ndob"), ls="--", lw=1.2,
               label=f"NDOB alone ({scored[0]}, worst joint)")
    for k, n in enumerate(names):
        if n in result.diverged:
            ax.plot(x[k] + 0.4 - width / 2, 0.0, "x", color=color("truth"), ms=9, mew=2,
                    clip_on=False)
            ax.text(x[k] + 0.4 - width / 2, 0.07 * max(base), "closed loop\ndiverged",
                    ha="center", va="bottom", fontsize=8)
    ax.set_xticks(x + 0.4 - width / 2, names, rotation=25, ha="right")
    ax.set_ylabel("worst-joint NRMSE [%]")
    ax.set_ylim(0, 1.15 * max(max(base), tallest))
    ax.set_title("Separation of the external torque vs sensing quality")
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.tight_layout()
    return fig


def write(result: SensingResult, out: Path, note: str | None = None) -> str:
    """metrics.json/.md and sensing.png (``note``: its footnote); returns the table."""
    from phantom_ctrl.io.output import write_metrics

    table = metrics_table(result)
    write_metrics(out, table, {
        name: {"sensors": None if s is None else s.model_dump(),
               "diverged": result.diverged.get(name),
               "train_seconds": result.train_seconds.get(name),
               **{t: m.as_dict() for t, m in result.metrics.get(name, {}).items()}}
        for name, s in result.sensors.items()})
    save_figure(plot(result), out / "sensing.png", note=note)
    return table

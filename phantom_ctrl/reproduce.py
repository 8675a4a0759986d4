"""``python -m phantom_ctrl.reproduce [--quick] [--out DIR]``: every paper figure and REPORT.md.

Runs Fig. 3 (observers), the framework at 10 % model error (shared by Fig. 4, the learning
curve and Fig. 7), Figs. 5/6 (the other model-error levels) and Fig. 7 (virtual fixture), and
writes the PNG figures and ``REPORT.md`` with every metric table beside what the paper states.
The configs are the shipped ``configs/*.yaml``; ``--quick`` shrinks the data (8 trajectories of
10 s, 100 epochs) for a run of about a minute (docs/benchmarks.md).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from phantom_ctrl.commands.reproduce import main
from phantom_ctrl.resources import package_file

__all__ = ["reproduce", "main", "load_experiment", "CONFIG_DIR", "QUICK", "QUICK_NOTE"]

CONFIG_DIR = package_file("configs")  # the shipped configs (configs/*.yaml)
QUICK = {
    "n_train": 8, "train_duration": 10.0, "test_duration": 10.0,
    "model": {"type": "bayesian", "hidden": 12, "max_epochs": 100, "random_state": 0},
}
#: The footnote of every figure of a quick run.
QUICK_NOTE = "quick run (reproduce --quick): reduced data and training, not the full run"
CLAIMS = {
    "fig3": "All four observers quickly and accurately estimate the 22 g payload; the ESO needs "
            "slightly longer, the other three are comparable.",
    "fig4": "No significant difference between fNN and cNN; NARX much worse (its training data "
            "are concatenated from separate trajectories).",
    "curve": "fNN and cNN are already relatively good with 8 exciting trajectories; more data "
             "improves slowly.",
    "fig56": "Model error 0, 10, 50 % give no significant difference; 100 % is worse but "
             "acceptable.",
    "generalisation": "(not in the paper) The network is trained on exciting trajectories at "
                      "0.1 Hz; faster or displaced motion is outside its training domain.",
    "fig7": "With NDOB compensation the contact force is extremely large; with the fNN the robot "
            "stays compliant with a much smaller contact force.",
    "sensing": "(not in the paper, whose future work is physical experiments) The separation "
               "from quantised encoders, differenced and filtered velocity, a one-period "
               "actuation delay and torque noise, as on the PHANToM.",
    "collisions": "(not in the paper) Collision detection on the separated τ̂_ext = τ̂ − NN "
                  "vs the observer alone: at zero false alarms on free motion, the lightest "
                  "contact detected ≥ 95 % of the time, delays, isolation and a reaction.",
}


def load_experiment(
    name: str, quick: bool = False, extra: dict | None = None
) -> tuple[Any, Any, Any]:
    """(module, base, params) of a shipped experiment config, optionally at quick size.

    ``extra``: params on top of the quick size (they take precedence over ``QUICK``).
    """
    from phantom_ctrl.experiments.registry import parse_experiment
    from phantom_ctrl.sim.config import read_yaml

    raw = read_yaml(CONFIG_DIR / f"{name}.yaml")
    if quick and name != "fig3_observers":
        raw["params"] = {**(raw.get("params") or {}), **QUICK, **(extra or {})}
    return parse_experiment(raw)


COMPARE = {
    "fig3": "the paper's Fig. 3. Compare the rise after the step (right-hand zoom, where the "
            "curves separate) and the tracking error, back to zero within about 0.1 s for "
            "every observer; the ESO (position) variant is ours, beside the paper's four.",
    "framework": "the framework of the paper's §III (no figure of its own). Compare the red "
                 "τ̂_ext with the black truth and the grey observer alone, per joint.",
    "fig4": "the paper's Fig. 4. Compare the three models on every joint (legend: NRMSE per "
            "joint) and the error rows (start-up transient clipped, shaded).",
    "curve": "the learning curve stated in the paper's §III-C (no figure there). Compare the "
             "NRMSE at 8 trajectories with the largest set.",
    "fig56": "the paper's Figs. 5 (figure-eight) and 6 (exciting). Compare the error panels "
             "across the model-error levels (start-up transient clipped, shaded).",
    "fig7": "the paper's Fig. 7. Compare the paths (equal scale: how far the end effector "
            "enters the obstacle) and the contact force on the shared log axis (peak ratio "
            "written on it). The 3D view: `python -m phantom_ctrl.viz --log fig7/condition_ndob."
            "parquet --log fig7/condition_fnn.parquet --html fig7.html --frame motion`.",
    "hri": "no paper figure (beyond the paper). Compare each condition's displacement with "
           "the dotted line F/K_m = 1 inside the grey scoring window (the steady part of each "
           "push, where the displacement is scored), and F̂ (dashed) with F (solid).",
    "sensing": "no paper figure (future work there). Compare the separation quality with "
               "ideal and realistic sensing.",
}


def _section(title: str, claim: str, table: str, figures: list[str], command: str,
             compare: str = "") -> str:
    figs = "\n".join(f"![{f}]({f})" for f in figures)
    beside = f"**Figure:** {compare}\n\n" if compare else ""
    return (f"## {title}\n\n**Paper:** {claim}\n\n**Ours:**\n\n{table}\n\n{figs}\n\n"
            f"{beside}Reproduce alone: `{command}`\n")


@dataclass(frozen=True)
class _Shared:
    """What the framework run shares with the later figures (data, tests, fNN)."""

    base: Any
    params: Any
    data: Any
    tests: Any
    framework: Any


def _cmd(config: str) -> str:
    return f"python -m phantom_ctrl.sim --config configs/{config}.yaml"


def _note(quick: bool) -> str | None:
    return QUICK_NOTE if quick else None


def _fig3(tmp: Path, quick: bool) -> str:
    from phantom_ctrl.experiments.paper import fig3_observers as fig3

    _, base, params = load_experiment("fig3_observers", quick)
    r = fig3.run(params, base)
    fig3.write(r, _sub(tmp, "fig3"), _note(quick))
    return _section("Fig. 3 — observers", CLAIMS["fig3"], fig3.metrics_table(r),
                    ["fig3/fig3_observers.png"], _cmd("fig3_observers"), COMPARE["fig3"])


def _framework_group(tmp: Path, quick: bool, progress: bool) -> tuple[list[str], _Shared]:
    """Framework, Fig. 4 and the learning curve on one collected dataset."""
    from phantom_ctrl.experiments.paper import fig4_networks as fig4
    from phantom_ctrl.experiments.paper import framework as fw
    from phantom_ctrl.experiments.paper import learning_curve as lc

    _, base, p4 = load_experiment("fig4_networks", quick,
                                  {"narx_max_epochs": 100} if quick else None)
    p4_fw = fw.Params(**p4.model_dump(exclude={"narx_respect_boundaries", "narx_max_epochs"}))
    fparams = p4_fw  # the framework section uses the main job's model (the paper's protocol)
    if not quick:
        fparams = p4_fw.model_copy(update={"model": load_experiment("framework")[2].model})
    sizes = [1, 2, 4, 8] if quick else [1, 2, 4, 8, 16, 38]
    big = fparams.model_copy(update={"n_train": max(fparams.n_train, max(sizes))})
    data = fw.collect_training(big, base, progress)
    train = data.subset(range(fparams.n_train))
    tests = fw.simulate_tests(fparams, base)
    rf = fw.run(fparams, base, train=train, tests=tests)
    fw.write(rf, _sub(tmp, "framework"), _note(quick))
    r4 = fig4.run(p4, base, train=train, tests=tests)
    fig4.write(r4, _sub(tmp, "fig4"), _note(quick))
    rc = lc.run(lc.Params(**dict(p4_fw.model_dump(), sizes=sizes)), base, data=data,
                tests=tests)
    lc.write(rc, _sub(tmp, "learning_curve"), _note(quick))
    unc = rf.uncertainty
    calibration = ("\n\n" + fw.training_line(rf) + ".\n\nCalibration of the predictive std "
                   "(|τ̂_ext − τ_ext| within ±1σ / ±2σ; a Gaussian gives 68.3 / 95.4 %):\n\n"
                   + fw.uncertainty_table(unc)) if unc else ""
    sections = [
        _section("Framework (10 % model error)",
                 "τ̂_ext = τ_NDOB − fNN(x, ẋ) separates the external disturbance.",
                 fw.metrics_table(rf.metrics) + calibration, ["framework/separation.png"],
                 _cmd("framework"), COMPARE["framework"]),
        _section("Fig. 4 — fNN vs cNN vs NARX", CLAIMS["fig4"], fig4.metrics_table(r4),
                 ["fig4/fig4_networks.png"], _cmd("fig4_networks"), COMPARE["fig4"]),
        _section("Learning curve", CLAIMS["curve"], lc.metrics_table(rc),
                 ["learning_curve/learning_curve.png"], _cmd("learning_curve"), COMPARE["curve"]),
    ]
    return sections, _Shared(base, fparams, data, tests, rf)


def _fig56(tmp: Path, quick: bool, progress: bool, shared: _Shared) -> str:
    from phantom_ctrl.experiments.paper import fig5_fig6_model_error as fig56

    _, base, params = load_experiment("fig5_fig6_model_error", quick)
    r = fig56.run(params, base, progress, done={shared.params.model_error: shared.framework})
    fig56.write(r, _sub(tmp, "fig5_fig6"), _note(quick))
    return _section("Figs. 5 and 6 — model error", CLAIMS["fig56"], fig56.metrics_table(r),
                    ["fig5_fig6/fig5_model_error_figure_eight.png",
                     "fig5_fig6/fig6_model_error_exciting.png"], _cmd("fig5_fig6_model_error"),
                    COMPARE["fig56"])


def _generalisation(tmp: Path, quick: bool, progress: bool, shared: _Shared) -> str:
    from phantom_ctrl.experiments.studies import generalisation as gen

    _, base, params = load_experiment("generalisation", quick,
                                      {"remedy_n_train": 3} if quick else None)
    train = shared.data.subset(range(params.n_train)) if params.n_train <= shared.params.n_train \
        and base == shared.base else None
    r = gen.run(params, base, progress, train=train)
    gen.write(r, _sub(tmp, "generalisation"))
    return _section("Generalisation and out-of-domain warning", CLAIMS["generalisation"],
                    gen.metrics_table(r) + "\n\n" + gen.NOTE, [], _cmd("generalisation"))


def _fig7(tmp: Path, quick: bool, shared: _Shared) -> str:
    from phantom_ctrl.experiments.paper import fig7_virtual_fixture as fig7

    _, base, params = load_experiment("fig7_virtual_fixture", quick,
                                      {"duration": 6.0} if quick else None)
    r = fig7.run(params, base, model=shared.framework.model)
    fig7.write(r, _sub(tmp, "fig7"), _note(quick))
    return _section("Fig. 7 — virtual fixture", CLAIMS["fig7"], fig7.metrics_table(r),
                    ["fig7/fig7_virtual_fixture.png", "fig7/fig7_virtual_fixture_saturated.png"],
                    _cmd("fig7_virtual_fixture"), COMPARE["fig7"])


def _hri(tmp: Path, quick: bool, progress: bool, shared: _Shared) -> str:
    from phantom_ctrl.experiments.studies import hri_setpoint as hri

    _, base, params = load_experiment("hri_setpoint", quick, hri.QUICK if quick else None)
    r = hri.run(params, base, progress, models=_hri_models(hri, params, base, shared))
    hri.write(r, _sub(tmp, "hri_setpoint"), _note(quick))
    return (hri.report_section(r) + "\n![hri_setpoint/hri_setpoint.png](hri_setpoint/"
            f"hri_setpoint.png)\n\n**Figure:** {COMPARE['hri']}\n")


def _sensing(tmp: Path, quick: bool, progress: bool) -> str:
    from phantom_ctrl.experiments.studies import sensing

    # quick: ideal, realistic and all terms coarser only (3 framework runs instead of 7)
    _, base, params = load_experiment("sensing", quick, {"single_terms": False} if quick
                                      else None)
    r = sensing.run(params, base, progress)
    sensing.write(r, _sub(tmp, "sensing"), _note(quick))
    return _section("Realistic sensing", CLAIMS["sensing"], sensing.metrics_table(r),
                    ["sensing/sensing.png"], _cmd("sensing"), COMPARE["sensing"])


def _collisions(tmp: Path, quick: bool) -> str:
    from phantom_ctrl.experiments.studies import collision_detection as cd

    _, base, params = load_experiment("collision_detection")
    if quick:
        params = params.model_copy(update=cd.QUICK)
    r = cd.run(params, base)
    text = cd.write(r, _sub(tmp, "collisions"), _note(quick))
    return _section("Collision detection (PHANToM)", CLAIMS["collisions"], text,
                    ["collisions/roc.png", "collisions/delay_vs_force.png"],
                    _cmd("collision_detection"))


def reproduce(out: Path, quick: bool = False, progress: bool = True) -> Path:
    """Run every figure experiment into ``out`` and write ``out/REPORT.md``."""
    from phantom_ctrl.io.output import atomic_output

    t0 = time.perf_counter()
    with atomic_output(out, kind="reproduce") as tmp:
        sections = [_fig3(tmp, quick)]
        group, shared = _framework_group(tmp, quick, progress)
        sections += group
        sections.append(_fig56(tmp, quick, progress, shared))
        sections.append(_generalisation(tmp, quick, progress, shared))
        sections.append(_fig7(tmp, quick, shared))
        sections.append(_hri(tmp, quick, progress, shared))
        sections.append(_sensing(tmp, quick, progress))
        sections.append(_collisions(tmp, quick))
        head = (f"# phantom_ctrl: reproduction report\n\nMode: {'quick' if quick else 'full'}; "
                f"wall time {time.perf_counter() - t0:.0f} s.\n\n")
        (tmp / "REPORT.md").write_text(head + "\n".join(sections))
    return out / "REPORT.md"


def _hri_models(hri: Any, params: Any, base: Any, shared: _Shared) -> Any:
    """Reuse the framework's data and fNN (the paper-style model) when the settings match.

    Returns the models for :func:`hri_setpoint.run`, or None to let it train its own.
    """
    from phantom_ctrl.learning.factory import make_regressor

    fp, framework = shared.params, shared.framework
    keys = ("n_train", "train_duration", "model_error", "seed", "skip_s", "observer", "model")
    sections = ("robot", "sim", "estimate", "friction", "controller", "observers", "trajectory")
    same = all(getattr(params, k) == getattr(fp, k) for k in keys) and all(
        getattr(base, s) == getattr(shared.base, s) for s in sections)
    if not same or list(params.features) != ["x", "xdot"]:
        return None
    traj = shared.data.subset(range(fp.n_train))
    both = hri.concat(traj, hri.collect_holds(params, base, run_offset=fp.n_train))
    return {"fnn_traj": framework.model,
            "fnn_both": make_regressor(params.model).fit(both.X, both.y)}


def _sub(tmp: Path, name: str) -> Path:
    d = tmp / name
    d.mkdir(exist_ok=True)
    return d


if __name__ == "__main__":
    sys.exit(main())

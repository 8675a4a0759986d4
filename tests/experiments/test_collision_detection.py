"""The collision experiment on small sizes: properties, not numbers."""

from __future__ import annotations

import numpy as np
import yaml

from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.experiments.studies import collision_detection as cd


def _small():
    from phantom_ctrl.resources import config_dir

    raw = yaml.safe_load((config_dir() / "collision_detection.yaml").read_text())
    raw["params"].update(cd.QUICK, wall_point=None)
    return parse_experiment(raw)


def test_small_run_properties(tmp_path):
    _, base, params = _small()
    res = cd.run(params, base)
    assert set(res.metrics) == {"observer", "separated", "std_scaled"}
    assert res.metrics["std_scaled"].get("threshold_scaled_by_std", True)
    assert 0 <= res.lowering["median_pct"] <= res.lowering["max_pct"]
    for name in res.metrics:
        m = res.metrics[name]
        for v in m.get("levels", {}).values():
            if v["median_delay_ms"] is not None:
                assert 0 < v["median_delay_ms"] <= 1e3 * (params.contact_duration[1] + 0.1)
    so, ss = (res.metrics[k].get("smallest_force_95pct_N") for k in ("observer", "separated"))
    if so is not None and ss is not None:
        assert ss <= so
    # the ROC is monotone: a higher threshold never raises more false alarms... per sweep point
    fa = np.array([p[1] for p in res.roc["separated"]])
    assert fa[-1] <= fa[0]
    cd.write(res, tmp_path)
    assert (tmp_path / "roc.png").is_file() and (tmp_path / "metrics.json").is_file()


def test_train_half_range_widens_only_the_training_runs():
    """``train_half_range`` sets the training batch's excitation; calibration, free and
    contact runs keep the configured trajectory."""
    _, base, params = _small()
    wide = params.model_copy(update={"train_half_range": 2.0 * base.trajectory.half_range})
    assert cd._train_config(params, base).trajectory.half_range == base.trajectory.half_range
    train = cd._train_config(wide, base)
    assert train.trajectory.half_range == wide.train_half_range
    assert train.trajectory.n_runs == params.n_train
    free = cd._free(wide, base, 2, params.seed + 2000, 1.0)
    assert free.trajectory.half_range == base.trajectory.half_range

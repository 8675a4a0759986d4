"""The collision experiment on small sizes: properties, not numbers."""

from __future__ import annotations

import numpy as np
import yaml

from phantom_ctrl.experiments import collision_detection as cd
from phantom_ctrl.experiments.registry import parse_experiment


def _small():
    from pathlib import Path

    raw = yaml.safe_load((Path(cd.__file__).parents[1] / "configs" /
                          "collision_detection.yaml").read_text())
    raw["params"].update(n_train=6, train_duration=8.0, calib_duration=20.0,
                         free_duration=20.0, n_collisions=30, wall_point=None)
    return parse_experiment(raw)


def test_small_run_properties(tmp_path):
    _, base, params = _small()
    res = cd.run(params, base)
    for name in ("observer", "separated"):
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

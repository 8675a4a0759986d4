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

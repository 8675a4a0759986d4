"""Round trip: simulated free-motion runs → ROS 2 bags (jittered stamps) and CSV files →
``phantom_ctrl.learn`` → a model that separates a held-out test as the framework's does."""

from __future__ import annotations

import json

import joblib
import numpy as np
import pyarrow.parquet as pq
import pytest

from phantom_ctrl.experiments.paper import framework as fw
from phantom_ctrl.experiments.registry import parse_experiment
from phantom_ctrl.io.output import MANIFEST
from phantom_ctrl.learn import learn_from_logs
from phantom_ctrl.learning.factory import make_regressor
from phantom_ctrl.learning.separation import attach_separation, score_log
from phantom_ctrl.sim.config import parse_config, read_yaml
from phantom_ctrl.sim.run import simulate

# [s]; small, but enough for the fNN to generalise: one run of each kind below (12 runs
# separated the held-out exciting test 8× better than the NDOB alone, these 6 runs 4×)
N_RUNS, DURATION = 6, 6.0
GAP = (3.0, 3.02)  # [s] samples dropped from one bag: a 20 ms gap
# run b is written as KINDS[b % 6]
KINDS = ("sqlite3", "mcap", "csv", "csv", "csv_no_v", "csv")


def _aggregate(m, attr):
    return float(np.sqrt(np.mean(np.square(getattr(m, attr)))))


def _write(logio, tmp, log, b, names, dt, rng):
    t, q, v, tau = (np.array(log.t), log["q"][:, b], log["v"][:, b], log["tau_cmd"][:, b])
    kind = KINDS[b % len(KINDS)]
    if kind.startswith("csv"):
        return logio.write_csv(tmp / f"run{b}.csv", t, q, None if kind == "csv_no_v" else v, tau)
    stamps = t + rng.uniform(-0.3, 0.3, t.size) * dt  # jitter of ±0.3 control periods
    keep = ~((t >= GAP[0]) & (t < GAP[1])) if b == 1 else np.ones(t.size, bool)
    order = [2, 0, 1] if b % 2 else None  # joints in another order, plus one the robot lacks
    return logio.write_bag(tmp / f"run{b}_{kind}", stamps[keep], q[keep], v[keep], tau[keep],
                           list(names), kind, order=order, extra={"gimbal_roll": 0.0})


@pytest.fixture(scope="module")
def roundtrip(tmp_path_factory, logio):
    tmp = tmp_path_factory.mktemp("roundtrip")
    raw = read_yaml("configs/framework.yaml")
    raw["params"].update(n_train=N_RUNS, train_duration=DURATION, test_duration=DURATION)
    _, base, params = parse_experiment(raw)
    # the framework's own training on these runs (its 100 Hz log), and the held-out test
    ds = fw.collect_training(params, base)
    framework_model = make_regressor(params.model).fit(ds.X, ds.y)
    tests = fw.simulate_tests(params, base)
    # the same runs logged every control period, written as a robot would leave them
    train_cfg = fw.training_config(params, base)
    raw_1khz = train_cfg.model_dump(mode="json")
    raw_1khz["sim"]["log_every"] = 1
    log = simulate(parse_config(raw_1khz))
    rng = np.random.default_rng(3)
    names = ("theta1", "theta2", "theta3")
    paths = [_write(logio, tmp, log, b, names, train_cfg.sim.dt, rng) for b in range(N_RUNS)]
    cfg = {"robot": train_cfg.robot.model_dump(), "estimate": train_cfg.estimate.model_dump(),
           "observers": [params.observer], "model": params.model.model_dump(),
           "dt": train_cfg.sim.dt, "skip_s": params.skip_s}
    result = learn_from_logs(cfg, paths, out=tmp / "out")
    scores = {(name, test): score_log(attach_separation(log, model, params.observer),
                                      params.observer, params.skip_s)
              for name, model in (("learn", result.model), ("framework", framework_model))
              for test, log in tests.items()}
    return dict(result=result, scores=scores, out=tmp / "out", paths=paths, ds=ds)


@pytest.mark.parametrize("test", ["exciting", "figure_eight"])
def test_learned_from_logs_separates_as_well_as_the_framework(roundtrip, test):
    learn, frame = roundtrip["scores"]["learn", test], roundtrip["scores"]["framework", test]
    print(f"\nheld-out {test} test, NRMSE per joint: from logs {np.round(100 * learn.nrmse, 2)} "
          f"%, framework {np.round(100 * frame.nrmse, 2)} %, "
          f"NDOB alone {np.round(100 * learn.baseline_nrmse, 2)} %")
    assert _aggregate(learn, "rmse_Nm") <= 1.5 * _aggregate(frame, "rmse_Nm")
    assert 3 * _aggregate(learn, "rmse_Nm") <= _aggregate(learn, "baseline_rmse_Nm")


def test_gaps_split_the_log_and_are_reported(roundtrip):
    m = roundtrip["result"].metrics
    files = m["files"]
    gapped = files[roundtrip["paths"][1].name]
    assert m["n_gaps"] == 1 and len(gapped["gaps"]) == 1
    assert gapped["gaps"][0]["duration_s"] == pytest.approx(GAP[1] - GAP[0], abs=1e-3)
    assert len(gapped["segments"]) == 2
    # no sample was interpolated into the gap
    seg = [s for s in roundtrip["result"].segments if s.run == roundtrip["paths"][1].name]
    assert seg[0].segment.t[-1] < GAP[0] - 0.9e-3 and seg[1].segment.t[0] >= GAP[1] - 1e-3
    assert m["n_segments"] == N_RUNS + 1


def test_metrics_report_each_log(roundtrip):
    m = roundtrip["result"].metrics
    files = m["files"]
    assert len(files) == N_RUNS
    for path in roundtrip["paths"]:
        f = files[path.name]
        bag = path.suffix != ".csv"
        assert f["ignored_joints"] == (["gimbal_roll"] if bag else [])
        assert all(s["resampled"] == bag for s in f["segments"])  # CSV stamps are on dt
        assert (f["velocity"] == "logged") == (KINDS[int(path.stem[3:].split("_")[0]) % 6]
                                               != "csv_no_v")
    assert m["n_samples"] == sum(f["n_samples"] for f in files.values())
    assert m["n_train_samples"] == sum(f["n_train_samples"] for f in files.values())
    for f in files.values():  # the model fits every log about equally (all free motion)
        assert np.all(np.array(f["train_rmse_Nm"]) <= 2 * np.array(m["train_rmse_Nm"]))
    assert 0 < m["n_train_samples"] < m["n_samples"]
    assert all(0 < e < 0.5 for e in m["train_nrmse"])
    written = json.loads((roundtrip["out"] / "metrics.json").read_text())
    assert written["n_samples"] == m["n_samples"] and written["files"].keys() == files.keys()


def test_outputs_written(roundtrip):
    out, result = roundtrip["out"], roundtrip["result"]
    assert sorted(p.name for p in out.iterdir()) == [
        MANIFEST, "config.yaml", "dataset.parquet", "estimator.yaml", "metrics.json",
        "model.joblib", "network.npz", "network.yaml"]
    model = joblib.load(out / "model.joblib")
    X = roundtrip["ds"].X[:50]
    np.testing.assert_array_equal(model.predict(X), result.model.predict(X))
    table = pq.read_table(out / "dataset.parquet")
    cols = set(table.column_names)
    for stem in ("q", "v", "tau_cmd", "tau_hat_ndob"):
        assert {f"{stem}_{i}" for i in (1, 2, 3)} <= cols
    assert {"run", "t", "x_1", "x_3", "xdot_1", "xdot_3"} <= cols
    assert table.num_rows == result.metrics["n_samples"]
    runs = set(table.column("run").to_pylist())
    assert runs == {p.name for p in roundtrip["paths"]}


def test_the_learned_model_carries_the_training_acceleration_range(roundtrip):
    """Learned from the 1 kHz logs, the model's acceleration range (estimated at the control
    period) is the framework's from its 100 Hz log of the same runs: the 5 Hz estimate of q̈
    does not depend on the sample rate."""
    from phantom_ctrl.learning.domain import acceleration_bound, acceleration_bound_of

    learned = acceleration_bound_of(roundtrip["result"].model)
    np.testing.assert_allclose(learned, acceleration_bound(roundtrip["ds"].qdd), rtol=0.25)

"""Sweeps: expansion, validation, local joblib and Dask execution, resumption, determinism."""

from __future__ import annotations

import copy
import math
import os
import shutil
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from phantom_ctrl.errors import ConfigError
from phantom_ctrl.resources import config_dir
from phantom_ctrl.sim.config import parse_config, read_yaml
from phantom_ctrl.sim.run import simulate
from phantom_ctrl.sweep import TABLE_NAME, main, run_sweep
from phantom_ctrl.sweep.run import flatten_metrics, flatten_sim_metrics
from phantom_ctrl.sweep.spec import load_sweep, run_id

ROOT = Path(__file__).resolve().parents[1]
QUICK = str(config_dir() / "figure_eight_quick.yaml")
RUN_COLS = ["run_id", "status", "error", "computed", "wall_s", "worker", "warnings"]

# 2 model errors x (NDOB, GMO, an unstable stiffness, a q0 of the wrong length) = 8 runs,
# 4 fail
SMALL = {
    "base": QUICK,
    "fixed": {"sim.duration": 0.3},
    "grid": {"estimate.model_error": [0.0, 0.5]},
    "list": [
        {"observers": ["ndob"], "compensation.observer": "ndob"},
        {"observers": ["gmo"], "compensation.observer": "gmo"},
        {"controller.stiffness": 1.0e9},
        {"robot.q0": [0.0, 0.0]},
    ],
}


def _metric_cols(df: pd.DataFrame) -> list[str]:
    return [c for c in df.columns if c not in RUN_COLS and "." not in c and c != "observers"]


def _by_id(df: pd.DataFrame) -> pd.DataFrame:
    return df.sort_values("run_id").reset_index(drop=True)


@pytest.fixture(scope="module")
def local(tmp_path_factory):
    # The runs' two loops (NDOB, GMO) are compiled here first, into Numba's cache: the two
    # workers start the two runs of each at once and would each compile it (CPU that CI's
    # two cores share); a loop another test compiled first is only loaded
    base = read_yaml(QUICK)
    for name in ("ndob", "gmo"):
        simulate(dict(base, observers=[name], sim=dict(base["sim"], duration=0.01),
                      compensation={"source": "observer", "observer": name}))
    out = tmp_path_factory.mktemp("local")
    return out, run_sweep(SMALL, out, n_jobs=2)


# --- expansion and validation -----------------------------------------------------------


def test_grid_expansion_count_ids_and_overrides():
    sweep = load_sweep({
        "base": QUICK, "fixed": {"sim.duration": 0.4},
        "grid": {"estimate.model_error": [0.0, 0.1, 0.5], "sim.seed": [0, 1],
                 "controller.stiffness": [5.0, 7.5]},
        "list": [{"observers": ["ndob"]}, {"observers": ["ndob", "gmo"]}],
    })
    assert len(sweep.runs) == 3 * 2 * 2 * 2
    ids = [r.run_id for r in sweep.runs]
    assert len(set(ids)) == len(ids)
    assert [r.index for r in sweep.runs] == list(range(len(ids)))
    for spec in sweep.runs:
        cfg = parse_config(spec.resolved)
        assert cfg.sim.duration == 0.4
        assert cfg.estimate.model_error == spec.overrides["estimate.model_error"]
        assert cfg.sim.seed == spec.overrides["sim.seed"]
        assert cfg.controller.stiffness == spec.overrides["controller.stiffness"]
        assert [o.name for o in cfg.observer_list()] == spec.overrides["observers"]
        assert cfg.trajectory.type == "figure_eight"  # untouched base values survive
    # deterministic order: the first grid key varies slowest, list entries fastest
    assert [r.overrides["estimate.model_error"] for r in sweep.runs[:8]] == [0.0] * 8
    assert sweep.runs[0].overrides["observers"] != sweep.runs[1].overrides["observers"]


def test_run_ids_are_stable_and_depend_only_on_the_overrides():
    a = load_sweep({"base": QUICK, "grid": {"sim.seed": [0, 1]}})
    b = load_sweep({"base": QUICK, "fixed": {"sim.duration": 0.5}, "grid": {"sim.seed": [0, 1]}})
    assert [r.run_id for r in a.runs] == [r.run_id for r in b.runs]
    assert [r.config_hash for r in a.runs] != [r.config_hash for r in b.runs]
    assert a.runs[0].run_id == run_id({"sim.seed": 0})
    assert run_id({"a": 1, "b": [2]}) == run_id({"b": [2], "a": 1})
    assert run_id({"a": 1}) != run_id({"a": 2})


def test_relative_base_and_list_index_paths(tmp_path):
    base = yaml.safe_load(Path(QUICK).read_text())
    base["disturbances"] = [{"type": "payload", "mass": 0.022}]
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "base.yaml").write_text(yaml.safe_dump(base))
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(
        {"base": "sub/base.yaml", "grid": {"disturbances.0.mass": [0.01, 0.05]}}))
    sweep = load_sweep(tmp_path / "s.yaml")
    masses = [parse_config(r.resolved).disturbances[0].mass for r in sweep.runs]
    assert masses == [0.01, 0.05]


def _with(**changes):
    raw = copy.deepcopy(SMALL)
    raw.update(changes)
    return raw


@pytest.mark.parametrize("raw, fragment", [
    (_with(gird={"sim.seed": [0]}), "gird: unknown key"),
    (_with(grid={"estimate.nope": [0.0]}), "estimate.nope: unknown key"),
    (_with(grid={"estimate.model_error": [0.0, 2.0]}), "run 5/8"),
    (_with(grid={"estimate.model_error": []}), "no values"),
    (_with(grid={"robot.q0": [[0, 0, 0]]}), "in both grid and list"),
    (_with(list=[{"sim.seed": 1}, {"sim.seed": 1}]), "same overrides"),
    (_with(grid={"sim.duration.x": [1]}), "is not a section"),
    (_with(base="no/such/file.yaml"), "config file not found"),
])
def test_bad_sweep_configs_are_config_errors(raw, fragment):
    with pytest.raises(ConfigError, match=fragment.replace(".", r"\.")):
        load_sweep(raw)


def test_cli_bad_config_exits_2_with_one_line_and_no_outputs(tmp_path, capsys):
    bad = tmp_path / "bad.yaml"
    bad.write_text("base: x.yaml\ngrid: [unclosed\n")
    assert main(["--config", str(bad), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "malformed YAML" in err
    invalid = tmp_path / "invalid.yaml"
    invalid.write_text(yaml.safe_dump(_with(grid={"estimate.model_error": [3.0]})))
    assert main(["--config", str(invalid), "--out", str(tmp_path / "o"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "estimate.model_error" in err
    assert not (tmp_path / "o").exists()


# --- execution ---------------------------------------------------------------------------


def test_local_sweep_table(local):
    out, result = local
    df = pd.read_parquet(out / TABLE_NAME)
    assert len(df) == 8 and result.n_computed == 8 and result.n_cached == 0
    assert list(df.columns[:7]) == RUN_COLS
    assert f":{os.getpid()}" not in "".join(df.worker)  # ran in loky worker processes
    for col in ["estimate.model_error", "observers", "compensation.observer",
                "controller.stiffness", "robot.q0", "tracking_rms_mm",
                "tau_hat_ndob_rms_error_Nm_j1", "tau_hat_gmo_rms_error_Nm_j3"]:
        assert col in df.columns
    assert list(df["estimate.model_error"]) == [0.0] * 4 + [0.5] * 4
    assert list(df["controller.stiffness"]) == [7.5, 7.5, 1.0e9, 7.5] * 2  # base where unset
    ok, bad = df[df.status == "ok"], df[df.status == "error"]
    assert len(ok) == 4 and ok.error.isna().all()
    assert np.isfinite(ok["tracking_rms_mm"]).all() and (ok["tracking_rms_mm"] > 0).all()
    assert bad.error.str.startswith("GainError").sum() == 2  # refused before the first period
    assert bad.error.str.contains("plant's step is unstable").sum() == 2
    assert bad.error.str.contains("robot.q0").sum() == 2
    assert bad[_metric_cols(df)].isna().all().all()
    # each observer's columns are filled exactly on the runs that have that observer
    has_gmo = df.observers.str.contains("gmo") & (df.status == "ok")
    assert df.loc[has_gmo, "tau_hat_gmo_rms_error_Nm_j1"].notna().all()
    assert df.loc[~has_gmo, "tau_hat_gmo_rms_error_Nm_j1"].isna().all()
    assert sorted(p.stem for p in (out / "runs").glob("*.json")) == sorted(df.run_id)


def test_same_sweep_twice_gives_identical_metrics(local, tmp_path):
    _, first = local
    again = run_sweep(SMALL, tmp_path, n_jobs=1)  # fresh folder, in-process this time
    assert set(again.table.worker) == {f"{socket.gethostname()}:{os.getpid()}"}
    cols = _metric_cols(first.table)
    pd.testing.assert_frame_equal(first.table[cols], again.table[cols], check_exact=True)
    assert list(first.table.error.fillna("")) == list(again.table.error.fillna(""))


def test_rerun_reuses_finished_runs_and_computes_only_new_ones(local, tmp_path):
    src, first = local
    out = tmp_path / "resume"
    shutil.copytree(src, out)
    mtimes = {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")}
    again = run_sweep(SMALL, out, n_jobs=1)
    assert again.n_computed == 0 and not again.table.computed.any()
    assert {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("*.json")} == mtimes
    cols = _metric_cols(first.table)
    pd.testing.assert_frame_equal(first.table[cols], again.table[cols], check_exact=True)

    grown = _with(grid={"estimate.model_error": [0.0, 0.5, 0.2]})
    more = run_sweep(grown, out, n_jobs=1)
    assert len(more.table) == 12 and more.n_computed == 4 and more.n_cached == 8
    new = more.table[more.table.computed]
    assert (new["estimate.model_error"] == 0.2).all() and len(new) == 4
    for name, t in mtimes.items():
        assert (out / "runs" / name).stat().st_mtime_ns == t

    retried = run_sweep(grown, out, n_jobs=1, retry_failed=True)
    assert set(retried.table.run_id[retried.table.computed]) == set(
        retried.table.run_id[retried.table.status == "error"])


def test_changed_fixed_section_recomputes(local, tmp_path):
    src, first = local
    out = tmp_path / "changed"
    shutil.copytree(src, out)
    raw = _with(fixed={"sim.duration": 0.2}, list=SMALL["list"][:1])
    result = run_sweep(raw, out, n_jobs=1)
    assert result.n_computed == 2  # same run ids, but their resolved configs changed
    assert set(result.table.run_id) <= set(first.table.run_id)
    assert result.table.duration_s.max() < first.table.duration_s.min()


def test_dask_local_cluster_gives_the_same_table(local, tmp_path):
    pytest.importorskip("distributed", reason="dask[distributed] is not installed "
                        "(pip install 'phantom_ctrl[dask]')")
    _, ref = local
    res = run_sweep(SMALL, tmp_path, local_cluster=1)  # a worker process imports for ≈ 3 s
    a, b = _by_id(ref.table), _by_id(res.table)
    assert list(a.run_id) == list(b.run_id) and list(a.status) == list(b.status)
    assert list(a.error.fillna("")) == list(b.error.fillna(""))
    cols = _metric_cols(a)
    assert list(b.columns) == list(a.columns)
    np.testing.assert_allclose(b[cols].to_numpy(), a[cols].to_numpy(), rtol=0, atol=1e-12)
    pids = {w.rsplit(":", 1)[1] for w in b.worker}
    assert str(os.getpid()) not in pids and len(pids) == 1  # on the cluster's worker


def test_dask_scheduler_address(tmp_path):
    distributed = pytest.importorskip("distributed", reason="dask[distributed] is not installed "
                                      "(pip install 'phantom_ctrl[dask]')")
    raw = {"base": QUICK, "fixed": {"sim.duration": 0.2}, "grid": {"sim.seed": [0, 1, 2]}}
    ref = run_sweep(raw, tmp_path / "ref", n_jobs=1).table
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  host="127.0.0.1", dashboard_address=None) as cluster:
        res = run_sweep(raw, tmp_path / "dask", scheduler=cluster.scheduler_address).table
    cols = _metric_cols(ref)
    pd.testing.assert_frame_equal(ref[cols], res[cols], check_exact=True)
    assert set(ref.worker).isdisjoint(res.worker)


def test_cli_runs_a_sweep_file(tmp_path):
    (tmp_path / "s.yaml").write_text(yaml.safe_dump(
        {"base": QUICK, "fixed": {"sim.duration": 0.2}, "grid": {"sim.seed": [0, 1]}}))
    proc = subprocess.run(
        [sys.executable, "-m", "phantom_ctrl.sweep", "--config", str(tmp_path / "s.yaml"),
         "--out", str(tmp_path / "o"), "--n-jobs", "1", "--quiet"],
        capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    assert "2 runs: 2 computed, 0 reused; 2 ok, 0 failed" in proc.stdout
    df = pd.read_parquet(tmp_path / "o" / TABLE_NAME)
    assert list(df["sim.seed"]) == [0, 1] and (df.status == "ok").all()


def test_experiment_sweep_flattens_framework_metrics(tmp_path):
    raw = {
        "base": str(ROOT / "configs" / "framework.yaml"),
        "fixed": {"params.n_train": 1, "params.train_duration": 0.6,
                  "params.test_duration": 0.4, "params.model.max_epochs": 5},
        "grid": {"params.model_error": [0.1]},
    }
    df = run_sweep(raw, tmp_path, n_jobs=1).table
    assert list(df.status) == ["ok"], df.error.tolist()
    for test in ["figure_eight", "exciting"]:
        for j in (1, 2, 3):
            rmse, rms = df[f"{test}_rmse_Nm_j{j}"][0], df[f"{test}_rms_true_Nm_j{j}"][0]
            assert math.isclose(df[f"{test}_nrmse_j{j}"][0], rmse / rms, rel_tol=1e-12)


def test_example_sweep_config_expands():
    sweep = load_sweep(ROOT / "configs" / "sweep_model_error.yaml")
    assert len(sweep.runs) == 12
    errors = sorted({parse_config(r.resolved).estimate.model_error for r in sweep.runs})
    assert errors == [0.0, 0.1, 0.5, 1.0]


# --- flattening --------------------------------------------------------------------------


def test_flatten_sim_metrics_names_runs_and_joints():
    single = {"n_runs": 1, "tracking_rms_mm": [0.5], "tau_hat_ndob_rms_error_Nm": [[1, 2, 3]]}
    assert flatten_sim_metrics(single) == {
        "n_runs": 1.0, "tracking_rms_mm": 0.5, "tau_hat_ndob_rms_error_Nm_j1": 1.0,
        "tau_hat_ndob_rms_error_Nm_j2": 2.0, "tau_hat_ndob_rms_error_Nm_j3": 3.0}
    batch = {"n_runs": 2, "tracking_rms_mm": [0.5, 0.6], "x_Nm": [[1, 2], [3, 4]]}
    flat = flatten_sim_metrics(batch)
    assert flat["tracking_rms_mm_r2"] == 0.6 and flat["x_Nm_r2_j1"] == 3.0


def test_flatten_metrics_nests_dataclasses_and_maps_none_to_nan():
    from phantom_ctrl.experiments.paper.step_metrics import StepMetrics

    flat = flatten_metrics({"ndob": StepMetrics(1.0, 2.0, 3.0, None),
                            "fig8": {"rmse_Nm": np.array([0.1, 0.2])}})
    assert flat["ndob_rise_time_ms"] == 1.0 and math.isnan(flat["ndob_rms_error_Nm"])
    assert flat["fig8_rmse_Nm_j2"] == 0.2


def test_sweep_runs_carry_their_sanity_warnings(tmp_path):
    """A run whose start pose is near-singular has the warning in its row and the summary.

    (The Kinova stretched up, bent 0.02 rad at the elbow: σ_min ≈ 6 mm, warned, not refused;
    its compiled loop is that of docs/getting-started.md's Kinova run.)
    """
    from phantom_ctrl.sweep.core import run_sweep, summary

    spec = tmp_path / "sweep.yaml"
    spec.write_text(
        "base:\n  robot: {name: kinova, q0: [0.0, 3.14159, 3.16159, 0.0, 3.14159, 0.0]}\n"
        "  friction: {enabled: false}\n"
        "  sim: {duration: 0.05}\ngrid:\n  sim.seed: [0]\n")
    result = run_sweep(spec, tmp_path / "out", n_jobs=1)
    assert "near-singular" in result.table["warnings"].iloc[0]
    assert "1 runs with sanity warnings" in summary(result)

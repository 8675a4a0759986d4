"""Recorded logs → replayed observer targets → the learned internal-disturbance model.

:func:`learn_from_logs` reads every log (:mod:`.logs`), cuts it at its gaps and resamples it
onto the control period (:mod:`.segments`), replays the observers on each segment
(:mod:`.replay`), and fits the framework's model NN(x, ẋ) ≈ τ̂_<first observer> on every
``train_every``-th sample at least ``skip_s`` after the start of its segment.
:func:`write_outputs` writes ``model.joblib``, ``dataset.parquet`` and ``metrics.json``
atomically.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.learn.config import LearnCfg, load_learn_config
from phantom_ctrl.learn.logs import read_joint_log
from phantom_ctrl.learn.replay import Replay, replay_segment
from phantom_ctrl.learn.segments import (
    CENTRAL_METHOD,
    VELOCITY_METHOD,
    Segment,
    Split,
    split_log,
)
from phantom_ctrl.sim.config import parse_config

__all__ = ["ReplayedSegment", "LearnResult", "learn_from_logs", "write_outputs", "dataset_columns"]


@dataclass(frozen=True)
class ReplayedSegment:
    """One segment of one log with its replayed observer estimates.

    Attributes:
        run: Name of the source log.
        segment: The samples on the control period.
        replay: x, ẋ and every observer's τ̂_dist along it.
        train: Which samples are training rows (t ≥ segment start + skip_s, every
            ``train_every``-th), shape (K,).
    """

    run: str
    segment: Segment
    replay: Replay
    train: np.ndarray


@dataclass(frozen=True)
class LearnResult:
    """What :func:`learn_from_logs` produced.

    Attributes:
        config: The validated config.
        model: The fitted regressor: ``predict([x, ẋ])`` (N, 6) → τ_int (N, n) [N·m].
        segments: Every replayed segment, log by log.
        observer: The observer whose estimate is the target.
        metrics: Training error, sample counts, segments and gaps per log (JSON-ready).
    """

    config: LearnCfg
    model: Any
    segments: tuple[ReplayedSegment, ...]
    observer: str
    metrics: dict[str, Any]


def _resolve(cfg: LearnCfg | dict | str | Path) -> LearnCfg:
    if isinstance(cfg, LearnCfg):
        return cfg
    if isinstance(cfg, dict):
        return parse_config(cfg, LearnCfg)
    return load_learn_config(cfg)


def _names(paths: Sequence[Path]) -> list[str]:
    """Each log's run name: its file name, or the path as given when names collide."""
    base = [p.name for p in paths]
    return [b if base.count(b) == 1 else str(p) for b, p in zip(base, paths, strict=True)]


def _split_all(cfg: LearnCfg, paths: Sequence[Path], joint_names: Sequence[str]) -> list:
    from phantom_ctrl.errors import LogError

    out = []
    for path, run in zip(paths, _names(paths), strict=True):
        log = read_joint_log(path, joint_names, cfg.topic)
        split = split_log(log, cfg.dt, cfg.max_gap, cfg.min_segment_s, cfg.velocity_cutoff)
        if not split.segments:
            med = float(np.median(np.diff(log.t)))
            raise LogError(f"log {path}: no gap-free segment of at least {cfg.min_segment_s} s "
                           f"(median stamp interval {1e3 * med:.3g} ms, dt = "
                           f"{1e3 * cfg.dt:.3g} ms, gaps above {cfg.max_gap}·dt)")
        out.append((run, path, log, split))
    return out


def learn_from_logs(
    cfg: LearnCfg | dict | str | Path,
    paths: Sequence[str | Path],
    out: str | Path | None = None,
) -> LearnResult:
    """Learn the internal-disturbance model from recorded logs.

    Args:
        cfg: A LearnCfg, a raw mapping or a YAML path.
        paths: The logs: CSV/Parquet tables or ROS 2 bags (see docs/learn_from_logs.md).
        out: If given, the folder :func:`write_outputs` writes to.

    Raises:
        ConfigError: On a bad config. LogError: On a bad log (nothing is written).
    """
    from phantom_ctrl.errors import ConfigError
    from phantom_ctrl.learning.domain import fit_acceleration_range
    from phantom_ctrl.learning.factory import make_regressor
    from phantom_ctrl.sim.build import build_estimate, load_robot_cfg

    cfg = _resolve(cfg)
    if not paths:
        raise ConfigError("no logs given")
    names = [o.name for o in cfg.observer_list()]
    if len(set(names)) != len(names):
        raise ConfigError("observers: each observer may appear only once")
    robot = load_robot_cfg(cfg.robot)
    estimate = build_estimate(cfg.estimate, robot)
    logs = _split_all(cfg, [Path(p) for p in paths], robot.actuated_names)
    observer = cfg.observer_list()[0].name
    replayed = _replay_all(cfg, logs, robot, estimate)
    X, y = _training_rows(replayed, observer)
    if X.shape[0] == 0:
        raise ConfigError(f"skip_s: {cfg.skip_s} s leaves no training samples")
    model = make_regressor(cfg.model)
    t0 = time.perf_counter()
    model.fit(X, y)
    # the training rows' acceleration range, estimated at the control period as the online
    # estimator does (docs/algorithms.md §12)
    fit_acceleration_range(model, _training_accelerations(replayed, cfg.dt))
    seconds = time.perf_counter() - t0
    metrics = _metrics(cfg, logs, replayed, observer, model, X, y, seconds)
    result = LearnResult(cfg, model, tuple(replayed), observer, metrics)
    if out is not None:
        write_outputs(result, out)
    return result


def _replay_all(cfg: LearnCfg, logs: list, robot: Any, estimate: Any) -> list[ReplayedSegment]:
    """Fresh observers replayed on every segment of every log; the training-row masks."""
    from phantom_ctrl.sim.build import build_observers

    replayed = []
    for run, _, _, split in logs:
        for seg in split.segments:
            observers = build_observers(cfg.observer_list(), robot.nv)
            rep = replay_segment(robot, estimate, observers, seg, cfg.dt)
            train = seg.t - seg.t[0] >= cfg.skip_s - 1e-9 * cfg.dt
            train &= np.arange(seg.t.size) % cfg.train_every == 0
            replayed.append(ReplayedSegment(run, seg, rep, train))
    return replayed


def _training_rows(replayed: Sequence[ReplayedSegment], observer: str):
    X = np.concatenate([np.concatenate([r.replay.x, r.replay.xdot], axis=1)[r.train]
                        for r in replayed])
    y = np.concatenate([r.replay.tau_hat[observer][r.train] for r in replayed])
    return X, y


def _training_accelerations(replayed: Sequence[ReplayedSegment], dt: float) -> np.ndarray:
    """The joint acceleration of every training row (N, n) [rad/s²], filtered per segment."""
    from phantom_ctrl.learning.domain import acceleration_rows

    return np.concatenate([acceleration_rows(r.segment.v[:, None, :], dt)[:, 0][r.train]
                           for r in replayed])


def _split_report(split: Split, log: Any, cutoff: float | None) -> dict[str, Any]:
    return {
        "n_stamps": int(log.t.size),
        "duration_s": float(log.t[-1] - log.t[0]),
        "n_samples": int(sum(s.t.size for s in split.segments)),
        "velocity": "logged" if log.v is not None else (
            f"{VELOCITY_METHOD}, {cutoff:g} Hz" if cutoff is not None else CENTRAL_METHOD),
        "ignored_joints": list(log.ignored),
        "gaps": [{"t_s": g.t_s, "duration_s": g.duration_s} for g in split.gaps],
        "segments": [{"t_start_s": float(s.t[0]), "duration_s": s.duration_s,
                      "n_samples": int(s.t.size), "resampled": s.resampled}
                     for s in split.segments],
        "short_segments_dropped": [{"t_start_s": a, "duration_s": b} for a, b in split.short],
    }


def _rmse(model: Any, X: np.ndarray, y: np.ndarray) -> np.ndarray:
    err = np.asarray(model.predict(X), dtype=float).reshape(y.shape) - y
    return np.sqrt(np.mean(err**2, axis=0))


def _metrics(cfg, logs, replayed, observer, model, X, y, seconds) -> dict[str, Any]:
    rmse, rms = _rmse(model, X, y), np.sqrt(np.mean(y**2, axis=0))
    files: dict[str, dict[str, Any]] = {}
    for run, path, log, split in logs:
        Xf, yf = _training_rows([r for r in replayed if r.run == run], observer)
        fit = _rmse(model, Xf, yf).tolist() if yf.shape[0] else None
        files[run] = dict(_split_report(split, log, cfg.velocity_cutoff), path=str(path),
                          n_train_samples=len(yf), train_rmse_Nm=fit)
    return {
        "observer": observer,
        "dt_s": cfg.dt,
        "n_samples": int(sum(r.segment.t.size for r in replayed)),
        "n_train_samples": int(X.shape[0]),
        "n_segments": len(replayed),
        "n_gaps": int(sum(len(f["gaps"]) for f in files.values())),
        "train_rmse_Nm": rmse.tolist(),
        "train_nrmse": (rmse / np.where(rms > 0, rms, np.nan)).tolist(),
        "target_rms_Nm": rms.tolist(),
        "train_seconds": seconds,
        "files": files,
    }


def dataset_columns(result: LearnResult) -> dict[str, np.ndarray]:
    """Columns run, segment, t, q_i, v_i, x_j, xdot_j, tau_cmd_i, tau_hat_<obs>_i, train."""
    parts: dict[str, list[np.ndarray]] = {}

    def add(name: str, a: np.ndarray) -> None:
        parts.setdefault(name, []).append(np.asarray(a))

    for r in result.segments:
        s, K = r.segment, r.segment.t.size
        add("run", np.full(K, r.run, dtype=object))
        add("segment", np.full(K, s.index))
        add("t", s.t)
        signals = [("q", s.q), ("v", s.v), ("x", r.replay.x), ("xdot", r.replay.xdot),
                   ("tau_cmd", s.tau_cmd)]
        signals += [(f"tau_hat_{nm}", h) for nm, h in r.replay.tau_hat.items()]
        for name, a in signals:
            for i in range(a.shape[1]):
                add(f"{name}_{i + 1}", a[:, i])
        add("train", r.train)
    return {k: np.concatenate(v) for k, v in parts.items()}


def write_outputs(result: LearnResult, out: str | Path) -> Path:
    """Write model.joblib, dataset.parquet and metrics.json into ``out`` (all or nothing)."""
    import joblib
    import pyarrow as pa
    import pyarrow.parquet as pq

    from phantom_ctrl.sim.output import atomic_output, write_json, write_yaml

    out = Path(out)
    with atomic_output(out) as tmp:
        joblib.dump(result.model, tmp / "model.joblib")
        pq.write_table(pa.table(dataset_columns(result)), tmp / "dataset.parquet")
        write_json(tmp / "metrics.json", result.metrics)
        write_yaml(tmp / "config.yaml", result.config.model_dump(mode="json"))
    return out

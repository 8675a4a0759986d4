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
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.io.robot_logs import read_joint_log
from phantom_ctrl.learn.config import LearnCfg, load_learn_config
from phantom_ctrl.learn.replay import Replay, replay_segment
from phantom_ctrl.learn.segments import (
    CENTRAL_METHOD,
    VELOCITY_METHOD,
    Segment,
    Split,
    split_log,
)
from phantom_ctrl.sim.config import parse_config

__all__ = ["ReplayedSegment", "LearnResult", "learn_from_logs", "write_outputs", "dataset_columns",
           "evaluate", "calibrate_std", "IDENTIFIED_FILE", "ESTIMATOR_FILE"]

#: The identified-model file in a learn folder.
IDENTIFIED_FILE = "identified.yaml"
#: The estimator's description in a learn folder (what :meth:`Estimator.load` reads).
ESTIMATOR_FILE = "estimator.yaml"


@dataclass(frozen=True)
class ReplayedSegment:
    """One segment of one log with its replayed observer estimates.

    Attributes:
        run: Name of the source log.
        segment: The samples on the control period (τ as the observers get it: with ĝ added
            when ``add_gravity``).
        replay: x, ẋ and every observer's τ̂_dist along it, on the estimate model used (the
            identified one when the config identifies).
        train: Which samples are the network's training rows (t ≥ segment start + skip_s,
            every ``train_every``-th, before the calibration slice), shape (K,).
        part: ``train``, ``holdout`` (the last ``holdout`` fraction of a training log) or
            ``test`` (a ``--test-log``).
        calibration: Which samples calibrate the network's std (the training segment's last
            ``calibration`` fraction, every ``train_every``-th), shape (K,).
        baseline: The replay on the config's own ``estimate`` (the URDF model) when the
            config identifies, else None (then ``replay`` is that one).
    """

    run: str
    segment: Segment
    replay: Replay
    train: np.ndarray
    part: str = "train"
    calibration: np.ndarray | None = None
    baseline: Replay | None = None


@dataclass(frozen=True)
class LearnResult:
    """What :func:`learn_from_logs` produced.

    Attributes:
        config: The validated config.
        model: The fitted regressor: ``predict(X)`` → τ_int (N, n) [N·m], X = [x, ẋ] or
            [x, ẋ, q, q̇] (:func:`~phantom_ctrl.learning.features.model_inputs`); None when
            the config has no network (``model: null``).
        segments: Every replayed segment, log by log.
        observer: The observer whose estimate is the target.
        metrics: Training error, sample counts, segments and gaps per log, the identification
            and the evaluation on training and held-out data (JSON-ready).
        identification: The identification stage's result, or None.
    """

    config: LearnCfg
    model: Any
    segments: tuple[ReplayedSegment, ...]
    observer: str
    metrics: dict[str, Any]
    identification: Any = None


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
                           f"{1e3 * cfg.dt:.3g} ms, gaps above {cfg.max_gap}·dt; a simulator "
                           "log needs sim.log_every: 1)")
        out.append((run, path, log, split))
    return out


def _cut(seg: Segment, t_cut: float) -> tuple[Segment | None, Segment | None]:
    """The samples of ``seg`` before and from ``t_cut`` [s], each None when empty."""
    k = int(np.searchsorted(seg.t, t_cut - 1e-9))

    def part(rows: slice) -> Segment | None:
        if seg.t[rows].size < 3:
            return None
        return Segment(seg.index, np.array(seg.t[rows]), np.array(seg.q[rows]),
                       np.array(seg.v[rows]), np.array(seg.tau_cmd[rows]), seg.resampled)

    return part(slice(0, k)), part(slice(k, None))


def _with_gravity(seg: Segment, robot: Any) -> Segment:
    """The segment with ĝ(q) of the robot's URDF model added to τ (``add_gravity``)."""
    g = np.asarray(robot.gravity(np.asarray(seg.q)))
    return replace(seg, tau_cmd=np.asarray(seg.tau_cmd) + g)


def _parts(cfg: LearnCfg, logs: list, test_logs: list, robot: Any) -> list:
    """(run, segment, part) of every log: the training logs cut at their held-out time."""
    out = []
    for run, _, log, split in logs:
        t_cut = log.t[0] + (1.0 - cfg.holdout) * (log.t[-1] - log.t[0])
        for seg in split.segments:
            seg = _with_gravity(seg, robot) if cfg.add_gravity else seg
            before, after = _cut(seg, t_cut) if cfg.holdout > 0 else (seg, None)
            out += [(run, s, p) for s, p in ((before, "train"), (after, "holdout")) if s]
    for run, _, _, split in test_logs:
        out += [(run, _with_gravity(s, robot) if cfg.add_gravity else s, "test")
                for s in split.segments]
    return out


def _progress(quiet: bool, text: str) -> None:
    if not quiet:
        import sys

        print(text, file=sys.stderr, flush=True)


def learn_from_logs(
    cfg: LearnCfg | dict | str | Path,
    paths: Sequence[str | Path],
    out: str | Path | None = None,
    test_paths: Sequence[str | Path] = (),
    quiet: bool = True,
) -> LearnResult:
    """Identify (optional), replay the observers and learn the internal disturbance from logs.

    Args:
        cfg: A LearnCfg, a raw mapping, a YAML path or the name of a shipped config
            (``learn_phantom``).
        paths: The training logs: CSV/Parquet tables or ROS 2 bags (see
            docs/learn_from_logs.md), or the names of shipped sample logs
            (``phantom_sample.csv``); their last ``holdout`` fraction is held out.
        out: If given, the folder :func:`write_outputs` writes to.
        test_paths: Logs used for evaluation only (never trained on).
        quiet: No stage lines on stderr.

    Raises:
        ConfigError: On a bad config. LogError: On a bad log (nothing is written).
    """
    from phantom_ctrl.errors import ConfigError
    from phantom_ctrl.resources import resolve_log
    from phantom_ctrl.sim.build import build_estimate, load_robot_cfg

    cfg = _resolve(cfg)
    if not paths:
        raise ConfigError("no logs given")
    names = [o.name for o in cfg.observer_list()]
    if len(set(names)) != len(names):
        raise ConfigError("observers: each observer may appear only once")
    robot = load_robot_cfg(cfg.robot)
    urdf_estimate = build_estimate(cfg.estimate, robot)
    logs = _split_all(cfg, [resolve_log(p) for p in paths], robot.actuated_names)
    tests = _split_all(cfg, [resolve_log(p) for p in test_paths], robot.actuated_names)
    parts = _parts(cfg, logs, tests, robot)
    if not any(p == "train" for _, _, p in parts):
        raise ConfigError(f"holdout: {cfg.holdout} leaves no training samples")
    identification, doc_estimate = None, urdf_estimate
    if cfg.identify is not None:
        _progress(quiet, "identifying the estimate model on the training part ...")
        logged = {run for run, _, log, _ in logs if log.v is not None}
        identification, doc_estimate = _identify(cfg, robot, parts, logged)
    observer = cfg.observer_list()[0].name
    _progress(quiet, f"replaying {', '.join(names)} on {len(parts)} segment(s) ...")
    replayed = _replay_all(cfg, parts, robot, doc_estimate,
                           urdf_estimate if identification is not None else None)
    model, seconds, gate = None, 0.0, None
    if cfg.model is not None:
        X, y = _training_rows(replayed, observer, cfg)
        if X.shape[0] == 0:
            raise ConfigError(f"skip_s: {cfg.skip_s} s leaves no training samples")
        _progress(quiet, f"training the {cfg.model.type} network on {X.shape[0]} rows ...")
        model, seconds, gate = _fit(cfg, replayed, observer, X, y, progress=not quiet)
    metrics = _metrics(cfg, logs + tests, replayed, observer, model, seconds)
    metrics["robot_warnings"] = list(robot.load_warnings)
    if model is not None and gate is not None:
        metrics["network_gate"] = gate
    if identification is not None:
        metrics["identification"] = _identification_report(identification)
    metrics["evaluation"] = evaluate(replayed, observer, model, cfg.skip_s)
    result = LearnResult(cfg, model, tuple(replayed), observer, metrics, identification)
    if out is not None:
        write_outputs(result, out)
    return result


def _identify(cfg: LearnCfg, robot: Any, parts: list, logged: set[str]) -> tuple[Any, Any]:
    """The identification on the training segments, and its estimate model (friction in).

    Logged velocities are used (zero-phase filtered); without them the angles are filtered
    and differentiated (zero-phase), not the causal estimate the observers get.
    """
    import tempfile

    from identification.model_file import write_identified
    from phantom_ctrl.learn.identify import identify_from_segments
    from phantom_ctrl.model.estimate import EstimateCfg
    from phantom_ctrl.sim.build import build_estimate

    assert cfg.identify is not None
    lag = 0 if cfg.torque == "measured" else 1
    rows = []
    for run, s, p in parts:
        if p != "train":
            continue
        # the torque simultaneous with each state: a commanded one acts from its own stamp
        tau = np.asarray(s.tau_cmd)
        if lag:
            tau = np.concatenate([tau[:1], tau[:-1]])
        rows.append((np.asarray(s.t), np.asarray(s.q),
                     np.asarray(s.v) if run in logged else None, tau))
    ident = identify_from_segments(robot, rows, cfg.identify)
    with tempfile.TemporaryDirectory() as tmp:
        path = write_identified(Path(tmp) / IDENTIFIED_FILE, ident.document)
        est_cfg = EstimateCfg(model_error=0.0, mass_matrix=cfg.estimate.mass_matrix,
                              identified=str(path), friction=True)
        estimate = build_estimate(est_cfg, robot)
    return ident, estimate


def _identification_report(ident: Any) -> dict[str, Any]:
    est = ident.document["estimation"]
    return {"condition_number": ident.condition_number, "n_rows": ident.n_rows,
            "n_base_parameters": ident.n_base, "residual_rms_Nm": ident.residual_rms_Nm,
            "physically_consistent": ident.physically_consistent, "method": est["method"],
            "friction": ident.document["friction"], "warnings": list(ident.warnings)}


def _replay_all(cfg: LearnCfg, parts: list, robot: Any, estimate: Any,
                baseline: Any) -> list[ReplayedSegment]:
    """Fresh observers replayed on every segment; the training and calibration masks.

    The observers' derived gains (an NDOB without Y, a ``bandwidth``) are those a simulation
    and the estimator built from the same sections get: at the estimate's M̂ at the robot's
    start posture (``robot.q0`` or its home posture), so the offline replay is the online
    estimate.
    """
    from phantom_ctrl.sim.build import build_observers, start_inertia, start_posture

    q_start = start_posture(cfg.robot, robot)

    def observers_of(model: Any) -> dict[str, Any]:
        M0 = start_inertia(robot, model, q_start).M_hat
        return build_observers(cfg.observer_list(), robot.nv, M0)

    replayed = []
    for run, seg, part in parts:
        rep = replay_segment(robot, estimate, observers_of(estimate), seg, cfg.dt, cfg.torque)
        base = None
        if baseline is not None:
            base = replay_segment(robot, baseline, observers_of(baseline), seg, cfg.dt,
                                  cfg.torque)
        rows = np.arange(seg.t.size) % cfg.train_every == 0
        settled = seg.t - seg.t[0] >= cfg.skip_s - 1e-9 * cfg.dt
        cal = np.zeros(seg.t.size, dtype=bool)
        if part == "train" and cfg.calibration > 0:
            cal = seg.t >= seg.t[0] + (1.0 - cfg.calibration) * (seg.t[-1] - seg.t[0])
        train = rows & settled & ~cal if part == "train" else np.zeros(seg.t.size, bool)
        replayed.append(ReplayedSegment(run, seg, rep, train, part, rows & settled & cal,
                                        base))
    return replayed


def _inputs(model: Any, r: ReplayedSegment) -> np.ndarray:
    """The model's inputs along a segment: [x, ẋ] or [x, ẋ, q, q̇]."""
    from phantom_ctrl.learning.features import model_inputs

    s = r.segment
    return model_inputs(model, r.replay.x, r.replay.xdot, np.asarray(s.q), np.asarray(s.v))


def _joint_features(cfg: LearnCfg) -> bool:
    return cfg.model is not None and any(f in ("q", "qdot", "tanh_qdot")
                                         for f in cfg.model.features)


def _all_inputs(cfg: LearnCfg, r: ReplayedSegment) -> np.ndarray:
    """[x, ẋ, q, q̇] when the config's network uses joint features, else [x, ẋ]."""
    cols = [r.replay.x, r.replay.xdot]
    if _joint_features(cfg):
        cols += [np.asarray(r.segment.q), np.asarray(r.segment.v)]
    return np.concatenate(cols, axis=1)


def _training_rows(replayed: Sequence[ReplayedSegment], observer: str,
                   cfg: LearnCfg, mask: str = "train") -> tuple[np.ndarray, np.ndarray]:
    use = [r for r in replayed if r.part == "train"]
    if not use:
        return np.zeros((0, 6)), np.zeros((0, 0))
    X = np.concatenate([_all_inputs(cfg, r)[getattr(r, mask)] for r in use])
    y = np.concatenate([r.replay.tau_hat[observer][getattr(r, mask)] for r in use])
    return X, y


def _fit(cfg: LearnCfg, replayed: list, observer: str, X: np.ndarray,
         y: np.ndarray, progress: bool = False) -> tuple[Any, float, dict[str, Any] | None]:
    """The fitted network and the gate's report.

    Trained (with ``progress``, the epochs on a progress bar), gated per joint and its std
    calibrated on the calibration rows (with ``calibration``), its acceleration range set.
    """
    from phantom_ctrl.errors import ConfigError
    from phantom_ctrl.learning.domain import fit_acceleration_range
    from phantom_ctrl.learning.factory import make_regressor, show_training

    assert cfg.model is not None
    t0 = time.perf_counter()
    model: Any
    plain = cfg.model.model_copy(update={"structure": "full", "clip_inputs": False})
    if cfg.model.structure == "joint":
        from phantom_ctrl.learning.jointwise import fit_jointwise

        if cfg.model.type != "bayesian":
            raise ConfigError("model.structure 'joint' needs model.type 'bayesian'")
        inner = show_training(make_regressor(plain.model_copy(update={"features": ["x", "xdot"]})),
                              progress)
        model = fit_jointwise(inner, cfg.model.features, X, y, cfg.model.joint_velocity_scale)
    else:
        model = show_training(make_regressor(plain), progress)
        model.fit(X, y)
    show_training(model, False)
    if cfg.model.clip_inputs:
        net = getattr(model, "estimator_", model)
        if not hasattr(net, "tanh_network"):
            raise ConfigError("model.clip_inputs needs a network of phantom_ctrl.learning "
                              "(type bayesian or cascade)")
        net.clip_inputs_ = True  # read by tanh_network(): every path evaluates it clipped
    gate = None
    if cfg.calibration > 0:
        Xc, yc = _training_rows(replayed, observer, cfg, "calibration")
        if Xc.shape[0] >= 10:
            gate = gate_joints(model, Xc, yc)
            calibrate_std(model, Xc, yc)
    # the training rows' acceleration range, estimated at the control period as the online
    # estimator does (docs/algorithms.md §12)
    fit_acceleration_range(model, _training_accelerations(replayed, cfg.dt))
    return model, time.perf_counter() - t0, gate


#: A joint keeps the network's output when it lowers the calibration slice's RMS by this much.
GATE_MARGIN = 0.02


def gate_joints(model: Any, X: np.ndarray, y: np.ndarray) -> dict[str, Any]:
    """Keep the network only on the joints where it lowers the error on held-out-in-time rows.

    Per joint, the RMS of the target (what the observer sees on the estimate model) and of
    the target minus the network on the calibration rows; a joint whose network does not lower
    it by :data:`GATE_MARGIN` gets a zero output (its weights to that output and its output
    offset zeroed, its std the noise alone), so there τ̂_ext is the estimate model's.

    Returns:
        ``keep`` (per joint), ``rms_without_Nm`` and ``rms_with_Nm`` on the calibration rows.
    """
    from phantom_ctrl.learning.domain import std_model

    y = np.asarray(y, dtype=float)
    before = np.sqrt(np.mean(y**2, axis=0))
    after = np.sqrt(np.mean((y - np.asarray(model.predict(X)).reshape(y.shape)) ** 2, axis=0))
    keep = after < (1.0 - GATE_MARGIN) * before
    net = getattr(model, "estimator_", model)
    if not keep.all() and hasattr(net, "_layout") and std_model(model) is not None:
        _zero_outputs(net, ~keep)
    elif not keep.all():
        keep[:] = True  # a model of another kind is used as it is
    return {"keep": keep.tolist(), "rms_without_Nm": before.tolist(),
            "rms_with_Nm": after.tolist()}


def _zero_outputs(net: Any, drop: np.ndarray) -> None:
    """Make the outputs ``drop`` of a fitted Bayesian network exactly zero."""
    from phantom_ctrl.learning.mapminmax import MapMinMax

    layout = net._layout
    w = np.array(net._w)
    _, w2b = layout.unpack(w)
    w2b[drop, :] = 0.0
    idx = np.flatnonzero(np.repeat(drop, layout.n_out_cols)) + layout.n_hidden_params
    cov = np.array(net.posterior_cov_)
    cov[idx, :] = 0.0
    cov[:, idx] = 0.0
    offset = np.array(net.y_map_.offset)
    offset[drop] = 0.0
    for a in (w, cov):
        a.setflags(write=False)
    net._w, net.posterior_cov_ = w, cov
    net.y_map_ = MapMinMax._frozen(offset, net.y_map_.gain)
    W1b, W2b = layout.unpack(net._w)
    net.coefs_ = [W1b[:, :-1].T, W2b[:, :layout.n_hidden].T]
    net.intercepts_ = [W1b[:, -1], W2b[:, layout.n_hidden]]
    net.__dict__.pop("_net", None)


def calibrate_std(model: Any, X: np.ndarray, y: np.ndarray, quantile: float = 0.99) -> None:
    """Calibrate a Bayesian network's predictive std on rows it was not trained on.

    The output noise variance σ²_o becomes, per joint, what the held-out residual leaves
    beyond the epistemic variance (never below the in-sample value), so the ±2σ band is
    calibrated away from the training rows; the out-of-domain threshold becomes the
    ``quantile`` of the std on those rows.

    Args:
        model: A fitted model with a posterior (:func:`~phantom_ctrl.learning.domain.std_model`);
            other models are left as they are.
        X: The rows' inputs, as ``predict`` takes them.
        y: Their targets (N, n) [N·m].
        quantile: Of the std on the rows, the out-of-domain threshold per joint.
    """
    from phantom_ctrl.learning.domain import std_model

    inner = std_model(model)
    if inner is None:
        return
    mean, std = model.predict(X, return_std=True)
    e2 = np.mean((np.asarray(y) - np.asarray(mean).reshape(y.shape)) ** 2, axis=0)
    noise = np.asarray(inner.output_noise_var_, dtype=float)
    epistemic = np.mean(np.asarray(std) ** 2, axis=0) - noise
    calibrated = np.maximum(noise, e2 - np.maximum(epistemic, 0.0))
    calibrated = np.where(noise > 0, calibrated, noise)
    calibrated.setflags(write=False)
    inner.output_noise_var_ = calibrated
    std = np.asarray(model.predict(X, return_std=True)[1])
    threshold = np.quantile(std, quantile, axis=0)
    threshold.setflags(write=False)
    inner.std_threshold_ = threshold


def _training_accelerations(replayed: Sequence[ReplayedSegment], dt: float) -> np.ndarray:
    """The joint acceleration of every training row (N, n) [rad/s²], filtered per segment."""
    from phantom_ctrl.learning.domain import acceleration_rows

    return np.concatenate([acceleration_rows(r.segment.v[:, None, :], dt)[:, 0][r.train]
                           for r in replayed if r.part == "train"])


def evaluate(replayed: Sequence[ReplayedSegment], observer: str, model: Any,
             skip_s: float = 0.0) -> dict[str, Any]:
    """Per joint RMS of τ̂_ext (zero in free motion) on training and held-out data [N·m].

    Stages: ``urdf`` (the observer on the config's estimate model), ``identified`` (on the
    identified one, when the config identifies) and ``<last>+network`` (minus the network).
    Training rows are those at least ``skip_s`` [s] into their segment (the calibration
    slice included); held-out rows are every sample of the held-out and test segments (the
    observers' start-up included, as an online estimator started there sees it). With a
    network with a predictive std, also per joint the fraction of samples whose residual lies
    within ±2σ, the fraction its std flags out of domain, the fraction that is either, and the
    mean std.
    """
    out: dict[str, Any] = {"observer": observer, "unit": "N·m"}
    for part, name in (("train", "train"), ("holdout", "held_out")):
        rows = [r for r in replayed if (r.part == "train") == (part == "train")]
        if not rows:
            continue
        res = _residuals(rows, observer, model, skip_s if part == "train" else 0.0)
        stages = {k: _rms(v) for k, v in res.items() if k != "std"}
        ref = stages["urdf"]["rms_over_joints"]
        for s in stages.values():
            s["improvement_over_urdf"] = ref / s["rms_over_joints"] if s["rms_over_joints"] \
                else float("inf")
        entry: dict[str, Any] = {"n_samples": int(next(iter(res.values())).shape[0]),
                                 "stages": stages}
        if "std" in res and model is not None:
            from phantom_ctrl.learning.domain import std_model

            err, std = res[_last(res)], res["std"]
            inside = np.abs(err) <= 2.0 * std
            flagged = std > np.asarray(getattr(std_model(model), "std_threshold_", np.inf))
            entry["coverage_2sigma"] = np.mean(inside, axis=0).tolist()
            entry["flagged_std"] = np.mean(flagged, axis=0).tolist()
            entry["covered_or_flagged"] = np.mean(inside | flagged, axis=0).tolist()
            entry["mean_std_Nm"] = np.mean(std, axis=0).tolist()
        out[name] = entry
    return out


def _last(res: dict) -> str:
    return [k for k in res if k != "std"][-1]


def _residuals(rows: Sequence[ReplayedSegment], observer: str, model: Any,
               skip_s: float) -> dict[str, np.ndarray]:
    """τ̂_ext of each stage on the rows (the network's std too), stacked over segments.

    Rows at least ``skip_s`` [s] into their segment (0: every row).
    """
    from phantom_ctrl.learning.domain import std_model

    parts: dict[str, list[np.ndarray]] = {}
    has_std = model is not None and std_model(model) is not None
    for r in rows:
        keep = r.segment.t - r.segment.t[0] >= skip_s - 1e-12
        hat = r.replay.tau_hat[observer][keep]
        if r.baseline is not None:
            parts.setdefault("urdf", []).append(r.baseline.tau_hat[observer][keep])
            parts.setdefault("identified", []).append(hat)
        else:
            parts.setdefault("urdf", []).append(hat)
        if model is not None:
            X = _inputs(model, r)[keep]
            if has_std:
                nn, std = model.predict(X, return_std=True)
                parts.setdefault("std", []).append(np.asarray(std).reshape(hat.shape))
            else:
                nn = model.predict(X)
            name = ("identified" if r.baseline is not None else "urdf") + "+network"
            parts.setdefault(name, []).append(hat - np.asarray(nn).reshape(hat.shape))
    return {k: np.concatenate(v) for k, v in parts.items()}


def _rms(e: np.ndarray) -> dict[str, Any]:
    per = np.sqrt(np.mean(e**2, axis=0))
    return {"rms_Nm": per.tolist(), "rms_over_joints": float(np.sqrt(np.mean(per**2)))}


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


def _metrics(cfg: LearnCfg, logs: list, replayed: list, observer: str, model: Any,
             seconds: float) -> dict[str, Any]:
    X, y = _training_rows(replayed, observer, cfg)
    fitted = model is not None and X.shape[0] > 0
    files: dict[str, dict[str, Any]] = {}
    for run, path, log, split in logs:
        Xf, yf = _training_rows([r for r in replayed if r.run == run], observer, cfg)
        fit = _rmse(model, Xf, yf).tolist() if fitted and yf.shape[0] else None
        part = "test" if all(r.part == "test" for r in replayed if r.run == run) else "train"
        files[run] = dict(_split_report(split, log, cfg.velocity_cutoff), path=str(path),
                          part=part, n_train_samples=len(yf), train_rmse_Nm=fit,
                          duplicate_stamps=log.duplicate_stamps,
                          repeated_samples=log.repeated_samples)
    out: dict[str, Any] = {
        "observer": observer,
        "dt_s": cfg.dt,
        "n_samples": int(sum(r.segment.t.size for r in replayed)),
        "n_train_samples": int(X.shape[0]),
        "n_heldout_samples": int(sum(r.segment.t.size for r in replayed if r.part != "train")),
        "n_segments": len(replayed),
        "n_gaps": int(sum(len(f["gaps"]) for f in files.values())),
        "train_seconds": seconds,
        "files": files,
    }
    if fitted:
        rmse, rms = _rmse(model, X, y), np.sqrt(np.mean(y**2, axis=0))
        out.update(train_rmse_Nm=rmse.tolist(),
                   train_nrmse=(rmse / np.where(rms > 0, rms, np.nan)).tolist(),
                   target_rms_Nm=rms.tolist())
    return out


def evaluation_table(metrics: dict[str, Any]) -> str:
    """The evaluation as a text table: per joint RMS of τ̂_ext [N·m] by stage and part."""
    ev = metrics.get("evaluation") or {}
    lines = []
    for part, title in (("train", "training"), ("held_out", "held out")):
        entry = ev.get(part)
        if not entry:
            continue
        stages = entry["stages"]
        n = len(next(iter(stages.values()))["rms_Nm"])
        head = f"{'RMS of tau_ext_hat [N·m], ' + title:<44}" + "".join(
            f"{'j' + str(i + 1):>7}" for i in range(n)) + f"{'joints':>8}{'vs urdf':>9}"
        lines.append(head)
        for name, st in stages.items():
            lines.append(f"  {name:<42}" + "".join(f"{v:7.3f}" for v in st["rms_Nm"])
                         + f"{st['rms_over_joints']:8.3f}{st['improvement_over_urdf']:8.2f}×")
        if "coverage_2sigma" in entry:
            lines.append(f"  {'within ±2σ of the network [%]':<42}" + "".join(
                f"{100 * c:7.1f}" for c in entry["coverage_2sigma"]))
            lines.append(f"  {'within ±2σ or flagged out of domain [%]':<42}" + "".join(
                f"{100 * c:7.1f}" for c in entry["covered_or_flagged"]))
    return "\n".join(lines)


def dataset_columns(result: LearnResult) -> dict[str, np.ndarray]:
    """Columns run, segment, part, t, q_i, v_i, x_j, xdot_j, tau_cmd_i, tau_hat_<obs>_i, train.

    With a network also ``tau_nn_i`` (its prediction [N·m]); when the config identifies,
    ``tau_hat_<obs>_i`` are the replays on the identified model and ``tau_hat_urdf_<obs>_i``
    those on the config's own estimate.
    """
    parts: dict[str, list[np.ndarray]] = {}

    def add(name: str, a: np.ndarray) -> None:
        parts.setdefault(name, []).append(np.asarray(a))

    for r in result.segments:
        s, K = r.segment, r.segment.t.size
        add("run", np.full(K, r.run, dtype=object))
        add("segment", np.full(K, s.index))
        add("part", np.full(K, r.part, dtype=object))
        add("t", s.t)
        signals = [("q", s.q), ("v", s.v), ("x", r.replay.x), ("xdot", r.replay.xdot),
                   ("tau_cmd", s.tau_cmd)]
        signals += [(f"tau_hat_{nm}", h) for nm, h in r.replay.tau_hat.items()]
        if r.baseline is not None:
            signals += [(f"tau_hat_urdf_{nm}", h) for nm, h in r.baseline.tau_hat.items()]
        if result.model is not None:
            signals.append(("tau_nn", np.asarray(result.model.predict(_inputs(result.model, r)))
                            .reshape(s.q.shape)))
        for name, a in signals:
            for i in range(a.shape[1]):
                add(f"{name}_{i + 1}", a[:, i])
        add("train", r.train)
    return {k: np.concatenate(v) for k, v in parts.items()}


def estimator_description(result: LearnResult, network: str | None) -> dict[str, Any]:
    """The learn folder's ``estimator.yaml``: the sections :meth:`Estimator.load` builds from.

    Paths are relative to the folder; the estimate is the identified model (friction in) when
    the config identifies.
    """
    cfg = result.config
    estimate = cfg.estimate.model_dump(mode="json")
    if result.identification is not None:
        estimate = {"model_error": 0.0, "mass_matrix": cfg.estimate.mass_matrix,
                    "identified": IDENTIFIED_FILE, "friction": True}
    return {
        "format": "phantom_ctrl.estimator",
        "version": 1,
        "robot": cfg.robot.model_dump(mode="json", exclude_defaults=True),
        "estimate": estimate,
        "observers": [o.model_dump(mode="json") for o in cfg.observer_list()],
        "sim": {"dt": cfg.dt},
        "torque": cfg.torque,
        "add_gravity": cfg.add_gravity,
        "velocity_cutoff": cfg.velocity_cutoff,
        "network": network,
    }


def write_outputs(result: LearnResult, out: str | Path) -> Path:
    """Write the learn folder into ``out`` (all or nothing).

    ``estimator.yaml`` (what :meth:`~phantom_ctrl.estimator.Estimator.load` reads),
    ``identified.yaml`` (when identified), the network as data (``network.npz`` and
    ``network.yaml``) and as ``model.joblib``, ``dataset.parquet``, ``metrics.json``,
    ``config.yaml`` (the resolved config) and, with held-out data, ``heldout.png``.
    """
    import joblib
    import pyarrow as pa
    import pyarrow.parquet as pq

    from phantom_ctrl.io.output import atomic_output, write_json, write_yaml

    out = Path(out)
    with atomic_output(out, "learn") as tmp:
        network = None
        if result.identification is not None:
            from identification.model_file import write_identified

            write_identified(tmp / IDENTIFIED_FILE, result.identification.document)
        if result.model is not None:
            joblib.dump(result.model, tmp / "model.joblib")
            network = _store_network(result.model, tmp)
        pq.write_table(pa.table(dataset_columns(result)), tmp / "dataset.parquet")
        write_json(tmp / "metrics.json", result.metrics)
        write_yaml(tmp / "config.yaml", result.config.model_dump(mode="json"))
        write_yaml(tmp / ESTIMATOR_FILE, estimator_description(result, network))
        if result.metrics["evaluation"].get("held_out"):
            from phantom_ctrl.learn.figures import heldout_figure

            heldout_figure(result, tmp / "heldout.png")
    return out


def _store_network(model: Any, folder: Path) -> str | None:
    """The network as data in ``folder`` (its name), or None for a kind stored only by joblib."""
    from phantom_ctrl.errors import ModelError
    from phantom_ctrl.learning.store import save_network

    try:
        save_network(model, folder, "network")
    except ModelError:
        return None
    return "network"

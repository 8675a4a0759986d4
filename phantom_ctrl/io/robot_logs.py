"""Reading recorded joint logs: CSV or Parquet tables, and ROS 2 bags (sqlite3 or MCAP).

A table has the simulator's column names (:data:`phantom_ctrl.io.log.JOINT_SIGNALS`, 1-based):
``t`` [s], ``q_i`` [rad], ``tau_cmd_i`` [N·m] for i = 1..n, optionally ``v_i`` [rad/s];
other columns are ignored. A bag carries ``sensor_msgs/msg/JointState`` on a topic: ``name``
matched to the robot's actuated joints by name (other names are ignored), ``position``,
``velocity`` (may be empty) and ``effort`` (the commanded torque); the time is the header
stamp, or the bag's record time when every header stamp is zero. Bags are read with
``rosbags`` (no ROS install). Every defect is one :class:`~phantom_ctrl.errors.LogError`
naming the file and the problem.

Two driver artefacts are removed and counted (:func:`clean_samples`): a **duplicate stamp**
(a sample with the same stamp as the one before it: the later sample is kept) and a
**repeated sample** (every signal equal to the previous sample's under a new stamp while the
robot moves — a logged velocity is nonzero, or a single repeat between differing samples:
the driver sent the old state again; the repeat is dropped, so the interval is bridged by the
resampling). A robot at rest logging the same values is left as it is.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from phantom_ctrl.errors import LogError

__all__ = ["JointLog", "clean_samples", "read_joint_log", "read_table", "read_bag",
           "JOINT_STATE"]

JOINT_STATE = "sensor_msgs/msg/JointState"
_TABLES = (".csv", ".parquet", ".pq")
_BAGS = (".db3", ".mcap")


@dataclass(frozen=True)
class JointLog:
    """The recorded samples of one log, in the robot's actuated-joint order.

    Attributes:
        source: The log's name (file or bag directory name).
        t: Stamps, strictly increasing, shape (K,) [s] (bags: from the first stamp).
        q: Joint positions (K, n) [rad].
        tau_cmd: Commanded joint torques (K, n) [N·m].
        v: Joint velocities (K, n) [rad/s], or None when the log has none.
        ignored: Joint names in the log that the robot does not have (bags), ignored.
        duplicate_stamps: Samples dropped because their stamp equalled the next one's.
        repeated_samples: Samples dropped as repeats of the previous one (new stamp, same
            values).
    """

    source: str
    t: np.ndarray
    q: np.ndarray
    tau_cmd: np.ndarray
    v: np.ndarray | None = None
    ignored: tuple[str, ...] = ()
    duplicate_stamps: int = 0
    repeated_samples: int = 0

    def __post_init__(self) -> None:
        _check_samples(self)
        for a in (self.t, self.q, self.tau_cmd, self.v):
            if a is not None:
                a.setflags(write=False)


def _check_samples(log: JointLog) -> None:
    name = log.source
    if log.t.size < 2:
        raise LogError(f"log {name}: needs at least 2 samples, has {log.t.size}")
    arrays = {"t": log.t, "q": log.q, "tau_cmd": log.tau_cmd}
    if log.v is not None:
        arrays["v"] = log.v
    for key, a in arrays.items():
        bad = ~np.isfinite(a.reshape(a.shape[0], -1)).all(axis=1)
        if bad.any():
            k = int(np.argmax(bad))
            raise LogError(f"log {name}: {key} is NaN or infinite at sample {k} "
                           f"(t = {log.t[k]:.6g} s)")
    steps = np.diff(log.t)
    if np.any(steps <= 0):
        k = int(np.argmax(steps <= 0))
        raise LogError(f"log {name}: time is not strictly increasing at sample {k + 1} "
                       f"(t = {log.t[k + 1]:.9g} s after {log.t[k]:.9g} s)")


def clean_samples(source: str, t: np.ndarray, q: np.ndarray, tau: np.ndarray,
                  v: np.ndarray | None, ignored: tuple[str, ...] = ()) -> JointLog:
    """A JointLog without duplicate stamps and repeated samples, both counted (module doc).

    Raises:
        LogError: On NaN, time running backwards, or fewer than 2 samples left.
    """
    t = np.asarray(t, dtype=float)
    n_raw = t.size
    if n_raw >= 2 and np.all(np.isfinite(t)):
        keep = np.ones(n_raw, dtype=bool)
        keep[:-1] = np.diff(t) != 0  # of equal stamps, the last sample stays
        dup = int(n_raw - keep.sum())
        t, q, tau = t[keep], q[keep], tau[keep]
        v = None if v is None else v[keep]
        signals = np.concatenate([q, tau] + ([] if v is None else [v]), axis=1)
        same = np.zeros(t.size, dtype=bool)
        same[1:] = np.all(signals[1:] == signals[:-1], axis=1)
        moving = np.zeros(t.size, dtype=bool)
        if v is not None:
            moving = np.any(v != 0, axis=1)
        nxt = np.ones(t.size, dtype=bool)
        nxt[:-1] = np.any(signals[1:] != signals[:-1], axis=1)
        run = np.zeros(t.size, dtype=bool)  # the sample before is itself a repeat: at rest
        run[1:] = same[:-1]
        rep = same & (moving | (nxt & ~run))
        rep[-1] = rep[-1] and moving[-1]
        t, q, tau = t[~rep], q[~rep], tau[~rep]
        v = None if v is None else v[~rep]
        return JointLog(source, t, q, tau, v, ignored, dup, int(rep.sum()))
    return JointLog(source, t, q, tau, v, ignored)


def read_joint_log(path: str | Path, joint_names: Sequence[str], topic: str) -> JointLog:
    """Read a CSV/Parquet table or a ROS 2 bag (directory, ``.db3`` or ``.mcap``).

    Args:
        path: The log.
        joint_names: The robot's actuated joint names, in order (n of them).
        topic: The bag topic with ``sensor_msgs/msg/JointState``.

    Raises:
        LogError: On a missing or unreadable file, missing columns or joints, a wrong number
            of joints, NaN, non-increasing time, no such topic or a wrong message type.
    """
    path = Path(path)
    if not path.exists():
        raise LogError(f"log not found: {path}")
    suffix = path.suffix.lower()
    if path.is_dir() or suffix in _BAGS:
        return read_bag(path, joint_names, topic)
    if suffix in _TABLES:
        return read_table(path, len(joint_names))
    raise LogError(f"log {path}: unknown format {path.suffix!r}; expected a CSV or Parquet "
                   f"file ({', '.join(_TABLES)}) or a ROS 2 bag (directory, .db3, .mcap)")


# ------------------------------------------------------------------------------- tables
def _load_table(path: Path) -> dict:
    """The file's columns by name (pyarrow arrays)."""
    import pyarrow as pa

    try:
        if path.suffix.lower() == ".csv":
            import pyarrow.csv as pcsv

            table = pcsv.read_csv(path)
        else:
            import pyarrow.parquet as pq

            table = pq.read_table(path)
    except (pa.ArrowException, OSError) as exc:
        raise LogError(f"log {path}: cannot read: {exc}") from None
    return {name: table.column(name) for name in table.column_names}


def _column(columns: dict, path: Path, name: str) -> np.ndarray:
    import pyarrow as pa

    try:
        return np.asarray(columns[name].to_numpy(zero_copy_only=False), dtype=float)
    except (ValueError, TypeError, pa.ArrowException):
        raise LogError(f"log {path}: column {name} is not numeric") from None


def _indices(columns: dict, signal: str) -> list[int]:
    pattern = re.compile(rf"{signal}_(\d+)")
    return sorted(int(m.group(1)) for c in columns if (m := pattern.fullmatch(c)))


def _stack(columns: dict, path: Path, signal: str, n: int) -> np.ndarray:
    return np.stack([_column(columns, path, f"{signal}_{i}") for i in range(1, n + 1)], axis=1)


def read_table(path: str | Path, n: int) -> JointLog:
    """Read a CSV or Parquet log with columns ``t, q_i, tau_cmd_i`` (i = 1..n), optional ``v_i``.

    Raises:
        LogError: On missing columns, a number of joints other than n, non-numeric values,
            NaN or non-increasing time.
    """
    path = Path(path)
    cols = _load_table(path)
    want = ["t"] + [f"{s}_{i}" for s in ("q", "tau_cmd") for i in range(1, n + 1)]
    missing = [c for c in want if c not in cols]
    if missing:
        raise LogError(f"log {path}: missing columns {', '.join(missing)} (expected t, q_i, "
                       f"tau_cmd_i for i = 1..{n}, optional v_i)")
    for signal in ("q", "v", "tau_cmd"):
        found = _indices(cols, signal)
        if found and found != list(range(1, n + 1)):
            raise LogError(f"log {path}: columns {signal}_{found[0]}..{signal}_{found[-1]} "
                           f"({len(found)} joints), but the robot has {n} joints")
    v = _stack(cols, path, "v", n) if _indices(cols, "v") else None
    return clean_samples(path.name, _column(cols, path, "t"), _stack(cols, path, "q", n),
                         _stack(cols, path, "tau_cmd", n), v)


# --------------------------------------------------------------------------------- bags
def _open_bag(path: Path) -> Any:
    """An open rosbags Reader of a bag directory, .db3 or .mcap file."""
    from rosbags.rosbag2 import Reader

    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # noqa: BLE001 - rosbags raises many kinds on a bad bag
        raise LogError(f"log {path}: cannot read as a ROS 2 bag: {exc}") from None
    return reader


def _connections(reader: Any, path: Path, topic: str) -> list:
    conns = [c for c in reader.connections if c.topic == topic]
    if not conns:
        have = ", ".join(f"{c.topic} ({c.msgtype})" for c in reader.connections) or "none"
        raise LogError(f"log {path}: no topic {topic!r}; topics in the bag: {have}")
    types = {c.msgtype for c in conns}
    if types != {JOINT_STATE}:
        raise LogError(f"log {path}: topic {topic!r} carries {', '.join(sorted(types))}, "
                       f"not {JOINT_STATE}")
    return conns


def _order(names: tuple[str, ...], joint_names: Sequence[str], path: Path, k: int) -> np.ndarray:
    missing = [j for j in joint_names if j not in names]
    if missing:
        raise LogError(f"log {path}: message {k} has no joint(s) {', '.join(missing)}; "
                       f"expected the robot's joints {', '.join(joint_names)}, found "
                       f"{', '.join(names) or 'none'}")
    return np.array([names.index(j) for j in joint_names])


def read_bag(path: str | Path, joint_names: Sequence[str], topic: str) -> JointLog:
    """Read ``sensor_msgs/msg/JointState`` on ``topic`` from a ROS 2 bag (sqlite3 or MCAP).

    Raises:
        LogError: On an unreadable bag, no such topic (the bag's topics are listed), another
            message type, a robot joint missing from a message (expected and found names are
            listed), empty or inconsistent position/effort arrays, NaN or non-increasing time.
    """
    from rosbags.typesys import Stores, get_typestore

    path = Path(path)
    store = get_typestore(Stores.LATEST)
    reader = _open_bag(path)
    stamps, recorded, rows = [], [], []
    orders: dict[tuple[str, ...], np.ndarray] = {}
    extra: set[str] = set()
    try:
        for k, (conn, t_ns, raw) in enumerate(reader.messages(_connections(reader, path, topic))):
            msg: Any = store.deserialize_cdr(raw, conn.msgtype)
            names = tuple(msg.name)
            if names not in orders:
                orders[names] = _order(names, joint_names, path, k)
                extra.update(set(names) - set(joint_names))
            rows.append(_fields(msg, orders[names], len(names), path, k))
            stamps.append(msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec)
            recorded.append(t_ns)
    finally:
        reader.close()
    if not rows:
        raise LogError(f"log {path}: topic {topic!r} has no messages")
    return _bag_log(path, stamps, recorded, rows, tuple(sorted(extra)))


def _fields(msg: Any, order: np.ndarray, m: int, path: Path, k: int) -> tuple:
    pos, vel, eff = (np.asarray(a, dtype=float) for a in (msg.position, msg.velocity,
                                                            msg.effort))
    for key, a in (("position", pos), ("effort (commanded torque)", eff)):
        if a.size != m:
            raise LogError(f"log {path}: message {k}: {key} has {a.size} values for {m} names")
    if vel.size not in (0, m):
        raise LogError(f"log {path}: message {k}: velocity has {vel.size} values for {m} names")
    return pos[order], (vel[order] if vel.size else None), eff[order]


def _bag_log(path: Path, stamps: list, recorded: list, rows: list, extra: tuple) -> JointLog:
    ns = np.asarray(stamps if any(stamps) else recorded, dtype=np.int64)
    has_v = [r[1] is not None for r in rows]
    if any(has_v) and not all(has_v):
        k = has_v.index(False) if has_v[0] else has_v.index(True)
        raise LogError(f"log {path}: velocity is empty in some messages only (message {k})")
    q = np.stack([r[0] for r in rows])
    tau = np.stack([r[2] for r in rows])
    v = np.stack([r[1] for r in rows]) if all(has_v) else None
    return clean_samples(path.name, (ns - ns[0]) * 1e-9, q, tau, v, extra)

"""Writing joint logs as a real robot leaves them: ROS 2 bags and CSV files.

For converting your own recordings, and for making test logs from simulated runs: a bag with
``sensor_msgs/msg/JointState`` (position [rad], velocity [rad/s], effort = commanded torque
[N·m]) or a CSV with the columns :func:`~phantom_ctrl.learn.read_joint_log` reads.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

__all__ = ["write_bag", "write_csv"]


def write_bag(path: Path, t: np.ndarray, q: np.ndarray, v: np.ndarray | None, tau: np.ndarray,
              names: list[str], storage: str = "sqlite3", topic: str = "/joint_states",
              order: list[int] | None = None, extra: dict[str, float] | None = None,
              compress: bool = False) -> Path:
    """A ROS 2 bag (directory) with sensor_msgs/msg/JointState on ``topic``, stamps ``t`` [s].

    ``order`` permutes the joints in the messages; ``extra`` adds joints the robot lacks;
    ``compress`` zstd-compresses the storage file (``ros2 bag record --compression-mode file
    --compression-format zstd``).
    """
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.rosbag2.writer import CompressionFormat, CompressionMode
    from rosbags.typesys import Stores, get_typestore

    ts = get_typestore(Stores.ROS2_HUMBLE)
    JointState = ts.types["sensor_msgs/msg/JointState"]
    Header, Time = ts.types["std_msgs/msg/Header"], ts.types["builtin_interfaces/msg/Time"]
    plugin = StoragePlugin.MCAP if storage == "mcap" else StoragePlugin.SQLITE3
    order = list(range(len(names))) if order is None else order
    extra = extra or {}
    ns = 1_700_000_000 * 10**9 + np.round(t * 1e9).astype(np.int64)  # wall-clock-like stamps
    writer = Writer(path, version=9, storage_plugin=plugin)
    if compress:
        writer.set_compression(CompressionMode.FILE, CompressionFormat.ZSTD)
    with writer as w:
        conn = w.add_connection(topic, JointState.__msgtype__, typestore=ts)
        def row(a, k, fill):
            return np.array([a[k, i] for i in order] + [fill] * len(extra))

        for k in range(t.size):

            msg = JointState(
                header=Header(stamp=Time(sec=int(ns[k] // 10**9), nanosec=int(ns[k] % 10**9)),
                              frame_id=""),
                name=[names[i] for i in order] + list(extra),
                position=row(q, k, 0.0),
                velocity=np.array([]) if v is None else row(v, k, 0.0),
                effort=row(tau, k, 0.0),
            )
            w.write(conn, int(ns[k]), ts.serialize_cdr(msg, JointState.__msgtype__))
    return path


def write_csv(path: Path, t: np.ndarray, q: np.ndarray, v: np.ndarray | None,
              tau: np.ndarray, float_format: str = "%.17g") -> Path:
    """A CSV log with columns t, q_i, [v_i,] tau_cmd_i (full float precision by default)."""
    import pandas as pd

    cols = {"t": t}
    for name, a in (("q", q), ("v", v), ("tau_cmd", tau)):
        if a is not None:
            cols.update({f"{name}_{i + 1}": a[:, i] for i in range(a.shape[1])})
    pd.DataFrame(cols).to_csv(path, index=False, float_format=float_format)
    return path

"""Reading CSV/Parquet tables and ROS 2 bags; every defect is one LogError naming it."""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from phantom_ctrl.errors import LogError
from phantom_ctrl.learn import read_joint_log

NAMES = ("theta1", "theta2", "theta3")


def _signals(K=50, dt=1e-3, seed=0):
    rng = np.random.default_rng(seed)
    t = np.arange(K) * dt
    return t, rng.normal(size=(K, 3)), rng.normal(size=(K, 3)), rng.normal(size=(K, 3))


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("with_v", [True, False])
def test_table_round_trips_every_value(tmp_path, logio, suffix, with_v):
    t, q, v, tau = _signals()
    path = logio.write_csv(tmp_path / "log.csv", t, q, v if with_v else None, tau)
    if suffix == ".parquet":
        path = tmp_path / "log.parquet"
        pd.read_csv(tmp_path / "log.csv").assign(other=1.0).to_parquet(path)
    log = read_joint_log(path, NAMES, "/joint_states")
    assert log.source == path.name
    np.testing.assert_array_equal(log.t, t)
    np.testing.assert_array_equal(log.q, q)
    np.testing.assert_array_equal(log.tau_cmd, tau)
    assert (log.v is None) != with_v
    if with_v:
        np.testing.assert_array_equal(log.v, v)


@pytest.mark.parametrize("storage", ["sqlite3", "mcap"])
def test_bag_joints_matched_by_name(tmp_path, logio, storage):
    t, q, v, tau = _signals()
    bag = logio.write_bag(tmp_path / "bag", t, q, v, tau, list(NAMES), storage,
                          order=[2, 0, 1], extra={"gripper": 0.5})
    for path in (bag, next(bag.glob("*.db3" if storage == "sqlite3" else "*.mcap"))):
        log = read_joint_log(path, NAMES, "/joint_states")
        np.testing.assert_allclose(log.t, t - t[0], rtol=0, atol=1e-9)  # ns stamps
        np.testing.assert_array_equal(log.q, q)
        np.testing.assert_array_equal(log.v, v)
        np.testing.assert_array_equal(log.tau_cmd, tau)
        assert log.ignored == ("gripper",)


def test_bag_without_velocity(tmp_path, logio):
    t, q, _, tau = _signals()
    log = read_joint_log(logio.write_bag(tmp_path / "bag", t, q, None, tau, list(NAMES)),
                         NAMES, "/joint_states")
    assert log.v is None


def test_unknown_joint_names_list_expected_and_found(tmp_path, logio):
    t, q, v, tau = _signals()
    bag = logio.write_bag(tmp_path / "bag", t, q, v, tau, ["j1", "j2", "j3"])
    with pytest.raises(LogError, match=r"no joint\(s\) theta1.*expected .*theta1, theta2, "
                                       r"theta3, found j1, j2, j3"):
        read_joint_log(bag, NAMES, "/joint_states")


def test_missing_topic_lists_the_topics(tmp_path, logio):
    t, q, v, tau = _signals()
    bag = logio.write_bag(tmp_path / "bag", t, q, v, tau, list(NAMES), topic="/arm/joints")
    with pytest.raises(LogError, match=r"no topic '/joint_states'; topics in the bag: "
                                       r"/arm/joints \(sensor_msgs/msg/JointState\)"):
        read_joint_log(bag, NAMES, "/joint_states")


def _table(tmp_path, logio, edit):
    t, q, v, tau = _signals()
    df = pd.read_csv(logio.write_csv(tmp_path / "a.csv", t, q, v, tau))
    edited = edit(df)
    df = df if edited is None else edited
    df.to_csv(tmp_path / "b.csv", index=False)
    return tmp_path / "b.csv"


@pytest.mark.parametrize("edit, message", [
    (lambda df: df.loc.__setitem__((10, "t"), df.t[8]), r"not strictly increasing at sample 10"),
    (lambda df: df.loc.__setitem__((30, "t"), 0.0), r"not strictly increasing at sample 30"),
    (lambda df: df.loc.__setitem__((7, "q_2"), np.nan), r"q is NaN .* at sample 7"),
    (lambda df: df.loc.__setitem__((3, "tau_cmd_1"), np.inf), r"tau_cmd is NaN .* sample 3"),
    (lambda df: df.drop(columns=["tau_cmd_3"]), r"missing columns tau_cmd_3"),
    (lambda df: df.drop(columns=["t"]), r"missing columns t "),
    (lambda df: df.__setitem__("q_4", 0.0), r"q_1\.\.q_4 \(4 joints\), but the robot has 3"),
    (lambda df: df.__setitem__("q_1", "x"), r"column q_1 is not numeric"),
])
def test_bad_table_is_one_clear_error(tmp_path, logio, edit, message):
    with pytest.raises(LogError, match=message):
        read_joint_log(_table(tmp_path, logio, edit), NAMES, "/joint_states")


def test_missing_file_and_unknown_format(tmp_path):
    with pytest.raises(LogError, match="log not found"):
        read_joint_log(tmp_path / "nope.csv", NAMES, "/joint_states")
    (tmp_path / "log.txt").write_text("t\n0\n")
    with pytest.raises(LogError, match=r"unknown format '.txt'"):
        read_joint_log(tmp_path / "log.txt", NAMES, "/joint_states")
    (tmp_path / "broken.mcap").write_bytes(b"not a bag")
    with pytest.raises(LogError, match="cannot read as a ROS 2 bag"):
        read_joint_log(tmp_path / "broken.mcap", NAMES, "/joint_states")


def test_duplicate_stamps_and_repeated_samples_are_dropped_and_counted(tmp_path, logio):
    t, q, v, tau = _signals()
    df = pd.read_csv(logio.write_csv(tmp_path / "a.csv", t, q, v, tau))
    df.loc[10, "t"] = df.t[9]  # a duplicate stamp: the later sample stays
    cols = [c for c in df.columns if c != "t"]
    df.loc[20, cols] = df.loc[19, cols].to_numpy()  # the driver sent sample 19 again
    df.loc[1, cols] = df.loc[0, cols].to_numpy()  # the first sample repeated, new stamp
    df.to_csv(tmp_path / "b.csv", index=False)
    log = read_joint_log(tmp_path / "b.csv", NAMES, "/joint_states")
    assert (log.duplicate_stamps, log.repeated_samples) == (1, 2)
    assert log.t.size == t.size - 3
    stamps = np.round(log.t * 1e3).astype(int).tolist()  # [ms]
    assert 10 not in stamps and 20 not in stamps and 1 not in stamps
    np.testing.assert_array_equal(log.q[stamps.index(9)], q[10])


def test_a_robot_at_rest_is_not_a_repeat(tmp_path, logio):
    t, q, v, tau = _signals()
    q[10:20], v[10:20], tau[10:20] = q[10], 0.0, tau[10]  # at rest, exactly the same samples
    log = read_joint_log(logio.write_csv(tmp_path / "a.csv", t, q, v, tau), NAMES,
                         "/joint_states")
    assert (log.duplicate_stamps, log.repeated_samples, log.t.size) == (0, 0, t.size)

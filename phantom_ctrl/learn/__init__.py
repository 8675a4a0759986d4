"""Learning the internal-disturbance model from recorded logs (CSV, Parquet, ROS 2 bags).

- :func:`learn_from_logs`: logs → replayed observer targets → fitted NN(x, ẋ) (+ outputs).
- :class:`LearnCfg`: the config (``robot``, ``estimate``, ``observers``, ``model``, ``topic``,
  ``dt``); :func:`load_learn_config` reads it from YAML.
- :func:`read_joint_log`, :func:`split_log`, :func:`replay_segment`: the steps on their own.
- :func:`write_bag`, :func:`write_csv`: joint logs in the formats it reads.

The networks, datasets and separation live in :mod:`phantom_ctrl.learning`; this package only
brings recorded data to them. See docs/learn_from_logs.md.
"""

from phantom_ctrl.io.robot_logs import JointLog, read_joint_log
from phantom_ctrl.io.writers import write_bag, write_csv
from phantom_ctrl.learn.config import LearnCfg, load_learn_config
from phantom_ctrl.learn.pipeline import LearnResult, learn_from_logs, write_outputs
from phantom_ctrl.learn.replay import Replay, replay_segment
from phantom_ctrl.learn.segments import Gap, Segment, split_log

__all__ = [
    "LearnCfg",
    "load_learn_config",
    "learn_from_logs",
    "LearnResult",
    "write_outputs",
    "JointLog",
    "read_joint_log",
    "Segment",
    "Gap",
    "split_log",
    "Replay",
    "replay_segment",
    "write_bag",
    "write_csv",
]

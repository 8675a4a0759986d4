"""Reference trajectories: exciting series, the figure-eight of Eq. (9), set points, holds."""

from phantom_ctrl.trajectories.base import Reference, Trajectory
from phantom_ctrl.trajectories.exciting import ExcitingTrajectory
from phantom_ctrl.trajectories.figure_eight import FigureEight, quintic_blend
from phantom_ctrl.trajectories.holds import HoldsTrajectory
from phantom_ctrl.trajectories.setpoint import JointSetPoint, SetPoint

__all__ = [
    "Reference",
    "Trajectory",
    "ExcitingTrajectory",
    "FigureEight",
    "quintic_blend",
    "SetPoint",
    "JointSetPoint",
    "HoldsTrajectory",
]

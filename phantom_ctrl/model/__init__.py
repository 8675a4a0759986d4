"""Robot models: Pinocchio dynamics in actuated coordinates, loading, friction."""

from phantom_ctrl.model.friction import StribeckFriction
from phantom_ctrl.model.loading import load_phantom, load_robot
from phantom_ctrl.model.robot import RobotModel
from phantom_ctrl.model.terms import DynamicsTerms, State

__all__ = [
    "RobotModel",
    "load_phantom",
    "load_robot",
    "DynamicsTerms",
    "State",
    "StribeckFriction",
]

"""Disturbances on the true plant: payload, Eq. (8) force, fixtures, human, torque, collisions."""

from phantom_ctrl.disturbances.base import Disturbance, Effect
from phantom_ctrl.disturbances.collisions import Collisions, ContactSite
from phantom_ctrl.disturbances.fourier_force import FourierForce
from phantom_ctrl.disturbances.human import HumanForce
from phantom_ctrl.disturbances.joint_torque import JointTorque, TorqueFunction
from phantom_ctrl.disturbances.payload import PayloadWeight
from phantom_ctrl.disturbances.virtual_fixture import Box, FixtureRegion, HalfSpace, VirtualFixture

__all__ = [
    "Effect",
    "Disturbance",
    "PayloadWeight",
    "FourierForce",
    "VirtualFixture",
    "HalfSpace",
    "Box",
    "FixtureRegion",
    "HumanForce",
    "JointTorque",
    "TorqueFunction",
    "Collisions",
    "ContactSite",
]

"""Collision detection, isolation and reaction on estimated external torques."""

from phantom_ctrl.detection.detector import Detection, Detector, ThresholdDetector, detect
from phantom_ctrl.detection.isolation import isolate
from phantom_ctrl.detection.reaction import ReactiveController, Tap

__all__ = ["Detection", "Detector", "ThresholdDetector", "detect", "isolate",
           "ReactiveController", "Tap"]

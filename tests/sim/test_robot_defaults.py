"""Robot-dependent defaults: Table I on the PHANToM, scaled (null) on any other robot."""

from __future__ import annotations

from phantom_ctrl.controllers.impedance import ImpedanceCfg
from phantom_ctrl.model.estimate import EstimateCfg
from phantom_ctrl.model.loading import RobotCfg
from phantom_ctrl.sim.config import SimConfig, parse_config
from phantom_ctrl.sim.robot_defaults import apply_robot_defaults, is_phantom


def test_the_phantom_keeps_table_i():
    cfg = parse_config({})
    assert is_phantom(None) and is_phantom({"name": "phantom_premium"})
    assert cfg.estimate.mass_matrix == 1e-3 and cfg.controller.stiffness == 7.5
    assert cfg.controller.null_space is None
    assert apply_robot_defaults({"robot": {"name": "phantom"}}) == {"robot": {"name": "phantom"}}


def test_another_robot_gets_scaled_defaults_and_its_own_values_win():
    cfg = parse_config({"robot": {"name": "ur5"}})
    assert cfg.estimate.mass_matrix is None and cfg.controller.stiffness is None
    ns = cfg.controller.null_space
    assert ns is not None and ns.stiffness is None and ns.damping is None
    given = parse_config({"robot": {"urdf": "arm.urdf"},
                          "estimate": {"mass_matrix": 0.5},
                          "controller": {"stiffness": 300.0, "null_space": None}})
    assert given.estimate.mass_matrix == 0.5 and given.controller.stiffness == 300.0
    assert given.controller.null_space is None
    pd = parse_config({"robot": {"name": "z1"}, "controller": {"type": "pd_gravity"}})
    assert pd.controller.stiffness is None


def test_sections_given_as_models_get_the_same_defaults():
    cfg = SimConfig(robot=RobotCfg(name="panda"), estimate=EstimateCfg(model_error=0.0),
                    controller=ImpedanceCfg(damping=50.0))
    assert cfg.estimate.mass_matrix is None and cfg.estimate.model_error == 0.0
    assert cfg.controller.stiffness is None and cfg.controller.damping == 50.0
    kept = SimConfig(robot=RobotCfg(name="panda"), controller=ImpedanceCfg(stiffness=7.5))
    assert kept.controller.stiffness == 7.5

"""Dynamic identification of phantom_ctrl robots: base parameters, excitation, LS/WLS.

Pipeline (docs/algorithms.md §6–§7): a torque :class:`Regressor` in actuated coordinates,
:func:`base_parameters` by QR with column pivoting, an optimised exciting trajectory
(:func:`design_excitation`), data conditioning (:func:`condition`), OLS/WLS
(:func:`identify`), physically consistent standard parameters by SDP
(:func:`identify_consistent`), consistency checks, and the identified-model file that
:func:`phantom_ctrl.model.identified.load_identified` turns back into a RobotModel.
``phantom_ctrl`` never imports this package.
"""

from identification.base import BaseParameters, base_parameters
from identification.config import IdentificationConfig, load_identification_config
from identification.consistency import (
    BodyCheck,
    ConsistencyReport,
    body_check,
    check_consistency,
    check_parameters,
    pseudo_inertia,
)
from identification.consistent import (
    ConsistentEstimate,
    consistent_least_squares,
    identify_consistent,
)
from identification.data import JointData, condition, from_log, simulate_data
from identification.estimation import (
    Conditioning,
    Estimate,
    condition_number,
    identify,
    least_squares,
    prepare,
    row_weights,
)
from identification.excitation import ExcitationDesign, ExcitationProblem, design_excitation
from identification.model_file import identified_document, write_identified
from identification.pipeline import IdentificationResult, format_table, run_identification
from identification.regressor import FrictionTerms, Regressor
from identification.stribeck import StribeckFit, fit_stribeck

__all__ = [
    "BaseParameters",
    "BodyCheck",
    "ConsistentEstimate",
    "Conditioning",
    "ConsistencyReport",
    "Estimate",
    "ExcitationDesign",
    "ExcitationProblem",
    "FrictionTerms",
    "IdentificationConfig",
    "IdentificationResult",
    "JointData",
    "Regressor",
    "StribeckFit",
    "base_parameters",
    "body_check",
    "check_consistency",
    "check_parameters",
    "condition",
    "condition_number",
    "consistent_least_squares",
    "design_excitation",
    "fit_stribeck",
    "format_table",
    "from_log",
    "identified_document",
    "identify",
    "identify_consistent",
    "least_squares",
    "load_identification_config",
    "prepare",
    "pseudo_inertia",
    "row_weights",
    "run_identification",
    "simulate_data",
    "write_identified",
]

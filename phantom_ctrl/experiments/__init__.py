"""The experiments, by name (:mod:`~phantom_ctrl.experiments.registry`).

The paper's figures are in :mod:`phantom_ctrl.experiments.paper`, the studies beyond the paper
in :mod:`phantom_ctrl.experiments.studies`. A module's former path still imports
(``from phantom_ctrl.experiments import framework``, with a DeprecationWarning;
:mod:`phantom_ctrl.moved`).
"""

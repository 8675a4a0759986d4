"""The compiled core: the 1 kHz loop in Numba and what feeds it.

:mod:`~phantom_ctrl.sim.core.kernel` holds the loop (``run_periods``) and the estimation half
it shares with the online estimator, :mod:`~phantom_ctrl.sim.core.kernel_observers` the
observers' compiled sequence, :mod:`~phantom_ctrl.sim.core.plant_step` the plant's step,
:mod:`~phantom_ctrl.sim.core.lowering` the components lowered to plain arrays and
:mod:`~phantom_ctrl.sim.core.compiled` the driver that runs the loop for a
:class:`~phantom_ctrl.sim.engine.Simulation` (docs/design.md §3 and §6).
"""

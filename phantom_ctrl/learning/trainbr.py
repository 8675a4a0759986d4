"""MATLAB ``trainbr``: Levenberg-Marquardt with MacKay's evidence updates (docs/algorithms.md §4).

Minimises ``F = beta E_D + alpha E_W`` with ``E_D`` the sum of squared errors (all samples x
outputs, ``N_e`` terms) and ``E_W`` the sum of squared weights and biases (``n`` terms).
Each epoch takes one accepted LM step

    dw = -(beta J^T J + (mu + alpha) I)^-1 (beta J^T e + alpha w)

and then re-estimates the hyper-parameters at the new weights (MacKay 1992, Foresee & Hagan
1997): ``gamma = n - alpha tr[(beta J^T J + alpha I)^-1]``, ``alpha = gamma / (2 E_W)``,
``beta = (N_e - gamma) / (2 E_D)``. With ``regularization=False`` it is plain LM (``trainlm``:
``alpha = 0``, ``beta = 1``, no updates). The trainer is independent of the network: it sees a
:class:`LeastSquaresProblem`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
import scipy.linalg
from numpy.typing import NDArray

__all__ = ["LeastSquaresProblem", "TrainbrOptions", "TrainbrResult", "train_br"]

FloatArray = NDArray[np.float64]
_MU_FLOOR = 1e-20


class LeastSquaresProblem(Protocol):
    """What the trainer needs from a model: errors and their normal equations."""

    def sse(self, w: FloatArray) -> float:
        """Sum of squared errors ``E_D`` at ``w``."""
        ...

    def normal_equations(self, w: FloatArray) -> tuple[FloatArray, FloatArray, float]:
        """``(J^T J, J^T e, E_D)`` at ``w`` with ``J = de/dw``."""
        ...


@dataclass(frozen=True)
class TrainbrOptions:
    """Training parameters (MATLAB ``net.trainParam`` names in brackets).

    Attributes:
        max_epochs: Epoch limit [epochs].
        mu: Initial LM damping [mu].
        mu_dec: Factor applied to mu after an accepted step [mu_dec].
        mu_inc: Factor applied to mu after a rejected step [mu_inc].
        mu_max: Stop when mu reaches this value [mu_max].
        min_grad: Stop when ``||grad F|| = ||2 (beta J^T e + alpha w)||`` falls below [min_grad].
        regularization: False gives plain LM (``trainlm``) with ``alpha = 0``, ``beta = 1``.
        verbose: Show the epochs on a progress bar with ``E_D`` and ``gamma`` (stderr, only
            when it is a terminal, as the simulator's bar).
    """

    max_epochs: int = 1000
    mu: float = 0.005
    mu_dec: float = 0.1
    mu_inc: float = 10.0
    mu_max: float = 1e10
    min_grad: float = 1e-7
    regularization: bool = True
    verbose: bool = False


@dataclass(frozen=True)
class TrainbrResult:
    """Outcome of :func:`train_br`.

    Attributes:
        w: Final (last, not best) parameters.
        gamma: Effective number of parameters.
        alpha: Weight-decay hyper-parameter.
        beta: Inverse noise-variance hyper-parameter (``sigma^2 = 1 / (2 beta)``).
        n_epochs: Epochs completed.
        loss_curve: ``E_D`` at the start and after each epoch, length ``n_epochs + 1``.
        stop_reason: One of ``"max_epochs"``, ``"goal"``, ``"min_grad"``, ``"mu_max"``.
        mu: Final damping.
        jtj: Gauss-Newton matrix ``J^T J`` at ``w`` (for the posterior at the solution).
    """

    w: FloatArray
    gamma: float
    alpha: float
    beta: float
    n_epochs: int
    loss_curve: FloatArray
    stop_reason: str
    mu: float
    jtj: FloatArray


@dataclass
class _State:
    """Mutable loop state of one training run."""

    w: FloatArray
    jtj: FloatArray
    jte: FloatArray
    e_d: float
    gamma: float
    alpha: float
    beta: float
    mu: float

    @property
    def e_w(self) -> float:
        return float(self.w @ self.w)

    @property
    def objective(self) -> float:
        return self.beta * self.e_d + self.alpha * self.e_w

    @property
    def grad_norm(self) -> float:
        return float(np.linalg.norm(2.0 * (self.beta * self.jte + self.alpha * self.w)))


def train_br(
    problem: LeastSquaresProblem, w0: FloatArray, n_terms: int, options: TrainbrOptions
) -> TrainbrResult:
    """Train with Bayesian-regularised Levenberg-Marquardt (MATLAB ``trainbr``).

    Args:
        problem: Supplies ``E_D`` and the normal equations.
        w0: Initial parameters, shape ``(n,)``.
        n_terms: Number of error terms ``N_e`` (samples x non-constant outputs).
        options: Training parameters.

    Returns:
        The final parameters, hyper-parameters and training record.
    """
    state = _initial_state(problem, np.array(w0, dtype=float), n_terms, options)
    curve, epoch = [state.e_d], 0
    bar = _progress_bar(options)
    while (reason := _stop_reason(state, epoch, options)) is None:
        _lm_step(problem, state, options)
        state.jtj, state.jte, state.e_d = problem.normal_equations(state.w)
        if options.regularization and state.mu <= options.mu_max:
            _mackay_update(state, n_terms)
        epoch += 1
        curve.append(state.e_d)
        if bar is not None:
            bar.set_postfix_str(f"E_D={state.e_d:.4g}, γ={state.gamma:.1f}", refresh=False)
            bar.update()
    if bar is not None:
        bar.refresh()  # the last epoch's figures, then the bar is cleared
        bar.close()
    return TrainbrResult(
        w=state.w, gamma=state.gamma, alpha=state.alpha, beta=state.beta, n_epochs=epoch,
        loss_curve=np.asarray(curve), stop_reason=reason, mu=state.mu,
        jtj=state.jtj,
    )


def _progress_bar(options: TrainbrOptions) -> Any:
    """The epochs' tqdm bar (None unless ``verbose``).

    ``disable=None``: no bar when stderr is not a terminal (logs, pipes, the tests).
    """
    if not options.verbose:
        return None
    from tqdm.auto import tqdm

    return tqdm(total=options.max_epochs, desc="training", unit="epoch", leave=False,
                disable=None)


def _initial_state(
    problem: LeastSquaresProblem, w: FloatArray, n_terms: int, options: TrainbrOptions
) -> _State:
    """MATLAB initialisation: ``gamma = n``, then beta and alpha from it; ``mu = mu_0``."""
    jtj, jte, e_d = problem.normal_equations(w)
    n = w.size
    state = _State(w=w, jtj=jtj, jte=jte, e_d=e_d, gamma=float(n), alpha=0.0, beta=1.0,
                   mu=options.mu)
    if options.regularization:
        beta = (n_terms - n) / (2.0 * e_d) if e_d > 0 else 1.0
        state.beta = beta if beta > 0 else 1.0
        state.alpha = n / (2.0 * state.e_w) if state.e_w > 0 else 1.0
    return state


def _stop_reason(state: _State, epoch: int, options: TrainbrOptions) -> str | None:
    """Check MATLAB's stopping rules in MATLAB's order."""
    if state.e_d <= 0.0:
        return "goal"
    if epoch >= options.max_epochs:
        return "max_epochs"
    if state.grad_norm <= options.min_grad:
        return "min_grad"
    if state.mu >= options.mu_max:
        return "mu_max"
    return None


def _lm_step(problem: LeastSquaresProblem, state: _State, options: TrainbrOptions) -> None:
    """Increase mu until a step lowers F (with the current alpha, beta); accept it."""
    eye = np.eye(state.w.size)
    rhs = -(state.beta * state.jte + state.alpha * state.w)
    f_old = state.objective
    while state.mu <= options.mu_max:
        lhs = state.beta * state.jtj + (state.mu + state.alpha) * eye
        try:
            dw = scipy.linalg.solve(lhs, rhs, assume_a="pos", check_finite=False)
        except (np.linalg.LinAlgError, ValueError):
            dw = np.full_like(rhs, np.nan)
        if np.all(np.isfinite(dw)):
            w_new = state.w + dw
            e_d_new = problem.sse(w_new)
            f_new = state.beta * e_d_new + state.alpha * float(w_new @ w_new)
            if np.isfinite(f_new) and f_new < f_old:
                state.w, state.e_d = w_new, e_d_new
                state.mu = max(state.mu * options.mu_dec, _MU_FLOOR)
                return
        state.mu *= options.mu_inc


def _mackay_update(state: _State, n_terms: int) -> None:
    """Evidence updates of gamma, alpha, beta at the new weights, using the old alpha.

    ``beta <= 0`` (possible only numerically, since ``gamma <= N_e``) and a singular
    Hessian keep the previous values; MATLAB has no such guard.
    """
    n = state.w.size
    hessian = state.beta * state.jtj + state.alpha * np.eye(n)
    try:
        inv = scipy.linalg.cho_solve(scipy.linalg.cho_factor(hessian), np.eye(n))
    except (np.linalg.LinAlgError, ValueError):
        return
    gamma = float(n - state.alpha * np.trace(inv))
    if not np.isfinite(gamma):
        return
    state.gamma = gamma
    state.alpha = gamma / (2.0 * state.e_w) if state.e_w > 0 else 1.0
    beta = (n_terms - gamma) / (2.0 * state.e_d) if state.e_d > 0 else 1.0
    if np.isfinite(beta) and beta > 0:
        state.beta = beta

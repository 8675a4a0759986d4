"""The Markdown tables and REPORT.md of the real-like Panda log (units in every header)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from phantom_ctrl.experiments.studies.real_like_panda import RealLikeResult

__all__ = ["plant_table", "friction_table", "motion_table", "check_table", "report"]


def _row(cells: list[str]) -> str:
    return "| " + " | ".join(cells) + " |"


def plant_table(result: RealLikeResult) -> str:
    """Per body: mass, centre-of-mass and rotational-inertia changes against the URDF."""
    rows = [_row(["body", "mass change [%]", "COM shift [% of radius of gyration]",
                  "rotational inertia change ‖ΔI‖/‖I‖ [%]"]), "|---|---|---|---|"]
    for b in result.bodies:
        rows.append(_row([b.body, f"{100 * b.mass:+.1f}", f"{100 * b.com:.1f}",
                          f"{100 * b.inertia:.1f}"]))
    if result.load_mass > 0:
        rows.append(f"\nplus an unmodelled {result.load_mass:.2f} kg load on the flange.")
    return "\n".join(rows)


def friction_table(result: RealLikeResult) -> str:
    """The plant's friction per joint (asymmetric levels and offset) [N·m, N·m·s/rad]."""
    f = result.friction
    if f is None:
        return "no friction in the plant."
    rows = [_row(["joint", "Fc+ [N·m]", "Fc− [N·m]", "Fs+ [N·m]", "Fs− [N·m]",
                  "Fv [N·m·s/rad]", "offset [N·m]"]), "|---|---|---|---|---|---|---|"]
    for i in range(f.nv):
        rows.append(_row([str(i + 1)] + [f"{a[i]:.3f}" for a in (
            f.Fc, f.Fc_negative, f.Fs, f.Fs_negative, f.Fv, f.offset)]))
    smooth = "sign(q̇)" if f.smooth_velocity is None else f"tanh(q̇ / {f.smooth_velocity:g} rad/s)"
    rows.append(f"\nStribeck velocity {np.max(f.vs):g} rad/s, smooth sign {smooth}.")
    return "\n".join(rows)


def motion_table(result: RealLikeResult) -> str:
    """Per joint: range, peak velocity and acceleration, tracking error."""
    m = result.motion
    rows = [_row(["joint", "range [rad]", "peak |q̇| [rad/s]", "peak |q̈| [rad/s²]",
                  "tracking RMS [mrad]"]), "|---|---|---|---|---|"]
    for i in range(m.range.size):
        rows.append(_row([str(i + 1), f"{m.range[i]:.2f}", f"{m.peak_velocity[i]:.2f}",
                          f"{m.peak_acceleration[i]:.2f}", f"{1e3 * m.tracking_rms[i]:.2f}"]))
    rows.append(f"\nlowest link-frame origin {m.lowest_frame:.3f} m above the base.")
    return "\n".join(rows)


def check_table(result: RealLikeResult) -> str:
    """Per joint: URDF-model and least-squares residual RMS, and the true τ_int RMS [N·m]."""
    c = result.check
    true = np.sqrt(np.mean(result.truth.tau_int ** 2, axis=0))
    rows = [_row(["joint", "URDF residual, whole log [N·m]", "URDF residual, test part [N·m]",
                  "LS residual, test part [N·m]", "true τ_int, whole log [N·m]"]),
            "|---|---|---|---|---|"]
    for i in range(c.urdf_rms.size):
        rows.append(_row([str(i + 1), f"{c.urdf_rms[i]:.3f}", f"{c.urdf_rms_test[i]:.3f}",
                          f"{c.ls_rms_test[i]:.3f}", f"{true[i]:.3f}"]))
    rows.append(_row(["all", f"{c.urdf_rms_all:.3f}",
                      f"{float(np.sqrt(np.mean(c.urdf_rms_test ** 2))):.3f}",
                      f"{c.ls_rms_test_all:.3f}", f"{float(np.sqrt(np.mean(true ** 2))):.3f}"]))
    return "\n".join(rows)


def report(result: RealLikeResult, summary: str) -> str:
    """REPORT.md: the files, the log, the true plant, the friction, the check."""
    name = result.name
    return "\n\n".join([
        f"# {name}: a realistic proxy of a real Franka Panda log",
        f"`{name}.csv` is what the learner reads: `t` [s], `q_i` [rad], `v_i` [rad/s] (the "
        f"filtered differences of the encoder angles), `tau_cmd_i` [N·m] (the **measured** "
        f"joint torque: the torque acting on the joints plus torque-sensor noise). "
        f"`{name}_truth.parquet` holds, per CSV row, the true state, q̈, applied torque, "
        f"sensor noise, friction and τ_int = M̂q̈ + Ŝq̇ + ĝ − τ (hats: the URDF model), and "
        f"τ_ext (zero: free motion).",
        "```\n" + summary + "\n```",
        "## The motion\n\n" + motion_table(result),
        "## The true plant against the URDF\n\n" + plant_table(result),
        "## The plant's friction\n\n" + friction_table(result),
        "## Least-squares check\n\nVelocity and torque low-passed (zero phase), q̈ their "
        "derivative; the URDF model's residual, and that of an ordinary least-squares fit "
        "(Pinocchio's joint-torque regressor + viscous, Coulomb tanh(q̇/ε), offset per joint) "
        "fitted on the first part and tested on the rest.\n\n" + check_table(result),
    ]) + "\n"

# Identification of the PHANToM (python -m identification --config ... --out DIR):
# QR base parameters of the 5-joint tree projected on θ, an exciting trajectory optimised for
# cond(W_b), open-loop simulated data with friction and measurement noise, WLS on the filtered
# data, physically consistent standard parameters by SDP (every body's pseudo-inertia positive
# definite), and the identified-model file for `estimate: {identified: DIR/identified_phantom.yaml}`.
robot: phantom
regressor:
  inertial: nonzero        # structural zeros of the URDF (symmetric bodies) fixed at 0
  armature: identify       # diag columns for the armature of `shoulder` and `drive3`
  viscous: true
  coulomb: true
  smooth_velocity: 0.01    # [rad/s] tanh(θ̇/ε) as the sign, same as the simulated plant
base:
  n_samples: 300
  seed: 0
excitation:
  n_harmonics: 5
  base_frequency: 0.2      # [Hz], period 5 s
  v_max: 2.0               # [rad/s]
  a_max: 10.0              # [rad/s^2]
  margin: 0.1              # [rad] from every actuated and tree joint limit
  criterion: cond
  n_random: 30
  n_restarts: 2
  maxiter: 30
  seed: 0
data:
  source: simulate
  duration: 20.0           # [s], 4 periods
  rate: 1000.0             # [Hz]
  friction:                # Table I Coulomb and viscous terms (no Stribeck excess)
    Fc: [0.0049, 0.0031, 0.001]
    Fv: [0.06, 0.048, 0.032]
    smooth_velocity: 0.01
  noise_q: 1.0e-4          # [rad] (about the encoder resolution at the joint)
  noise_tau: 1.0e-3        # [N·m]
  seed: 1
estimation:
  method: wls
  cutoff: 10.0             # [Hz] on θ, τ and the regressor columns (parallel filtering)
  trim: 0.5                # [s]
  decimate: 5
  stribeck: false
consistent:                # SDP of the pseudo-inertia LMIs (needs the `identification` extra)
  margin: 1.0e-6           # T J T ⪰ ε·1 per body, J scaled by the nominal body (dimensionless)
  prior_weight: 1.0        # λ towards the URDF values (dimensionless; 1 = one body scale)
  solver: CLARABEL
output: identified_phantom.yaml

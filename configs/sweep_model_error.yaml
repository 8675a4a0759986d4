# Sweep: tracking and estimate quality on the figure-eight of Eq. (9) as the paper's model error
# level e grows (S_hat = (1 - e) S, g_hat = (1 - e) g), for three compensation variants.
#   grid x list = 4 model errors x 3 variants = 12 runs of 20 s each.
# Run locally (joblib processes, all cores):
#   python -m phantom_ctrl.sweep --config configs/sweep_model_error.yaml --out out/sweep_model_error
# or on Dask: add --local-cluster 4 (loopback-only LocalCluster) or --scheduler tcp://HOST:8786.
# Output: out/sweep_model_error/sweep.parquet, one row per run: run_id, status, error, computed,
# wall_s, worker, warnings (sanity warnings, one per line), the override values (estimate.model_error,
# observers, compensation.*) and the metrics
# (tracking_rms_mm, tau_hat_<observer>_rms_error_Nm_j1..j3, ...). Finished runs are stored in
# out/sweep_model_error/runs/ and are not recomputed on a rerun; add a value to the grid and only
# the new runs are computed.
base: figure_eight.yaml        # relative to this file; or an inline mapping
fixed:                         # applied to every run (not part of the run ids)
  sim.duration: 20.0           # [s]
grid:                          # cartesian product; the first key varies slowest
  estimate.model_error: [0.0, 0.1, 0.5, 1.0]
list:                          # each entry is combined with every grid point
  - {observers: [ndob], compensation.observer: ndob}     # NDOB compensation (Eq. 7)
  - {observers: [gmo], compensation.observer: gmo}       # generalized-momentum observer
  - {observers: [ndob], compensation.source: none}       # no compensation, NDOB only logged

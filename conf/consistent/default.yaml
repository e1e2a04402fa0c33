# The history match of the twin on KMOC's reported RMS (stage=consistent; docs/readings.md
# item 21, docs/pipeline.md "The consistent twins"). Each input: its config keys (one
# value sets them all), its range [low, high] as docs/models.md documents it (widened only
# with a physics source, item 21), `log` for a range spanning a decade or more, its unit;
# `gravity: true` turns an angle (deg, from +y toward +x) into the vector (sin, cos, 0).
# The sizes and switches (wave, index, member, points_per_wave, members, ...) have their
# one default in pipeline/engine/config.py (ConsistentConf).
inputs:
  disk_mm: {keys: [robot.params.disk_mm], low: 0.6, high: 1.0, unit: mm}
  r_mm: {keys: [robot.params.r_mm], low: 2.75, high: 3.5, unit: mm}
  rod_d_mm: {keys: [robot.params.rod_d_mm], low: 0.7, high: 1.2, unit: mm}
  E_rod_MPa: {keys: [robot.params.E_rod_MPa], low: 1400, high: 1900, unit: MPa}
  k_cable_N_per_mm: {keys: [robot.params.k_cable_N_per_mm], low: 0.3, high: 60, log: true,
                     unit: N/mm}
  pretension_N: {keys: [robot.params.pretension_N], low: 0.5, high: 2.0, unit: N}
  disk_g: {keys: [robot.params.disk_g], low: 0.035, high: 0.5, log: true, unit: g}
  cable_travel_mm: {keys: [robot.params.cable_travel_mm], low: 5.0, high: 8.0, unit: mm}
  latency_ms: {keys: [effects.params.latency_ms, nitinol.robot.latency_ms], low: 0.0,
               high: 100.0, unit: ms}
  backlash_mm: {keys: [effects.params.backlash_mm], low: 0.02, high: 0.2, unit: mm}
  capstan_mu: {keys: [effects.params.capstan_mu], low: 0.05, high: 0.25, unit: "-"}
  noise_mm: {keys: [effects.params.noise_mm, nitinol.robot.noise_mm], low: 0.05, high: 0.2,
             unit: mm}
  bias_mm: {keys: [effects.params.bias_mm], low: 0.0, high: 0.1, unit: mm}
  dropout_p: {keys: [effects.params.dropout_p], low: 0.0, high: 0.05, unit: "-"}
  gravity_deg: {keys: [scene.gravity], low: -45.0, high: 45.0, gravity: true, unit: deg}
  nitinol_gravity_deg: {keys: [nitinol.robot.gravity], low: -45.0, high: 45.0, gravity: true,
                        unit: deg}
  nitinol_id_mm: {keys: [nitinol.robot.id_mm], low: 1.6, high: 1.9, unit: mm}
  nitinol_depth_frac: {keys: [nitinol.robot.depth_frac], low: 0.80, high: 0.85, unit: OD}
  nitinol_notch_h_mm: {keys: [nitinol.robot.notch_h_mm], low: 0.5, high: 0.8, unit: mm}
  nitinol_r_mm: {keys: [nitinol.robot.r_mm], low: 0.7, high: 0.85, unit: mm}
  nitinol_E_MPa: {keys: [nitinol.robot.E_MPa], low: 40000, high: 60000, unit: MPa}
  nitinol_plateau_load_MPa: {keys: [nitinol.robot.plateau_load_MPa], low: 400, high: 550,
                             unit: MPa}
  nitinol_plateau_unload_MPa: {keys: [nitinol.robot.plateau_unload_MPa], low: 150, high: 250,
                               unit: MPa}
  nitinol_beta: {keys: [nitinol.robot.beta], low: 0.05, high: 0.2, unit: "-"}
  nitinol_k_cable_N_per_mm: {keys: [nitinol.robot.k_cable_N_per_mm], low: 30, high: 300,
                             log: true, unit: N/mm}
  nitinol_pretension_N: {keys: [nitinol.robot.pretension_N], low: 0.2, high: 1.0, unit: N}
  nitinol_cable_travel_mm: {keys: [nitinol.robot.cable_travel_mm], low: 2.2, high: 3.5,
                            unit: mm}
  circle_radius_mm: {keys: [trajectory.paths.circle.radius_mm], low: 2.0, high: 6.0, unit: mm}
  square_side_mm: {keys: [trajectory.paths.square.side_mm], low: 4.0, high: 12.0, unit: mm}
  path_period_s: {keys: [trajectory.paths.circle.period_s, trajectory.paths.square.period_s,
                         trajectory.paths.infinity.period_s], low: 20.0, high: 80.0, unit: s}
  nitinol_circle_radius_mm: {keys: [nitinol.paths.circle.radius_mm], low: 1.5, high: 3.5,
                             unit: mm}
  nitinol_square_side_mm: {keys: [nitinol.paths.square.side_mm], low: 3.0, high: 7.0, unit: mm}
  nitinol_path_period_s: {keys: [nitinol.paths.circle.period_s, nitinol.paths.square.period_s],
                          low: 20.0, high: 80.0, unit: s}
  kmoc_gain: {keys: [baseline_kmoc.gain], low: 0.25, high: 1.0, unit: "-"}
  kmoc_z_weight: {keys: [baseline_kmoc.z_weight], low: 0.0, high: 4.0, unit: "-"}

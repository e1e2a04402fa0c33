# @package _global_
# Member e01 of the consistent twins by emulators, design point 84 of wave 1 (make consistent-emulated; docs/readings.md item 22).
# Written by the match: any stage runs on it with +member=e01.
consistent:
  member: e01
robot:
  params:
    disk_mm: 0.6138418793678283
    r_mm: 2.7850945584941655
    rod_d_mm: 0.8736293570138514
    E_rod_MPa: 1594.0289959311485
    k_cable_N_per_mm: 5.170783537801597
    pretension_N: 1.5680061499588192
    disk_g: 0.07236127469751154
    cable_travel_mm: 7.1191241424530745
effects:
  params:
    latency_ms: 28.898846171796322
    backlash_mm: 0.1641633109562099
    capstan_mu: 0.18595141526311637
    noise_mm: 0.13904118845239283
    bias_mm: 0.0737246316857636
    dropout_p: 0.015405696164816619
nitinol:
  robot:
    latency_ms: 28.898846171796322
    noise_mm: 0.13904118845239283
    gravity:
    - -0.575363282081
    - 0.81789797263
    - 0.0
    id_mm: 1.7357776291668414
    depth_frac: 0.8125762417912483
    notch_h_mm: 0.5567744911648334
    r_mm: 0.7624486381188035
    E_MPa: 47467.996925115585
    plateau_load_MPa: 547.86586756818
    plateau_unload_MPa: 236.6580099798739
    beta: 0.13084838520735503
    k_cable_N_per_mm: 160.53066786943893
    pretension_N: 0.6775537163019181
    cable_travel_mm: 2.7793271420523524
  paths:
    circle:
      radius_mm: 2.3675538152456284
      period_s: 39.31006200611591
    square:
      side_mm: 4.9882503636181355
      period_s: 39.31006200611591
scene:
  gravity:
  - 0.475333497251
  - 0.87980569809
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 2.199671745300293
      period_s: 29.062791597098112
    square:
      side_mm: 8.181794241070747
      period_s: 29.062791597098112
    'infinity':
      period_s: 29.062791597098112
baseline_kmoc:
  gain: 0.5811463610734791
  z_weight: 3.346692778170109

# @package _global_
# Member e06 of the consistent twins by emulators, design point 4 of wave 2 (make consistent-emulated; docs/readings.md item 22).
# Written by the match: any stage runs on it with +member=e06.
consistent:
  member: e06
robot:
  params:
    disk_mm: 0.9101513586938381
    r_mm: 3.219018556876108
    rod_d_mm: 0.7125060034915804
    E_rod_MPa: 1787.4821201898158
    k_cable_N_per_mm: 3.6405808373067967
    pretension_N: 0.8563030948862433
    disk_g: 0.1366651719540861
    cable_travel_mm: 7.965423350222409
effects:
  params:
    latency_ms: 83.17775037139654
    backlash_mm: 0.19427902787923815
    capstan_mu: 0.16905853897333145
    noise_mm: 0.10388714610598983
    bias_mm: 0.02214283971115947
    dropout_p: 0.04002760029397905
nitinol:
  robot:
    latency_ms: 83.17775037139654
    noise_mm: 0.10388714610598983
    gravity:
    - -0.641989947247
    - 0.7667130543
    - 0.0
    id_mm: 1.8424555659294128
    depth_frac: 0.8006072224583477
    notch_h_mm: 0.7081761294975877
    r_mm: 0.7031899516005069
    E_MPa: 57529.071755707264
    plateau_load_MPa: 401.38847972266376
    plateau_unload_MPa: 166.39928901568055
    beta: 0.19801728217862546
    k_cable_N_per_mm: 89.0828981235998
    pretension_N: 0.3278646804392338
    cable_travel_mm: 2.348363651800901
  paths:
    circle:
      radius_mm: 1.6554476451128721
      period_s: 73.76669600605965
    square:
      side_mm: 3.5232310444116592
      period_s: 73.76669600605965
scene:
  gravity:
  - 0.010680466739
  - 0.999942962188
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 5.03106614202261
      period_s: 45.11287519708276
    square:
      side_mm: 6.958883821964264
      period_s: 45.11287519708276
    'infinity':
      period_s: 45.11287519708276
baseline_kmoc:
  gain: 0.5508614447899163
  z_weight: 1.9955880716443062

# @package _global_
# Member e07 of the consistent twins by emulators, design point 99 of wave 1 (make consistent-emulated; docs/readings.md item 22).
# Written by the match: any stage runs on it with +member=e07.
consistent:
  member: e07
robot:
  params:
    disk_mm: 0.637868432700634
    r_mm: 2.953384847845882
    rod_d_mm: 0.9549540088512003
    E_rod_MPa: 1604.6875092200935
    k_cable_N_per_mm: 44.3550962339511
    pretension_N: 0.6661357427947223
    disk_g: 0.4384648688524534
    cable_travel_mm: 6.419365549460053
effects:
  params:
    latency_ms: 53.204258903861046
    backlash_mm: 0.08502367466688157
    capstan_mu: 0.11735574994236231
    noise_mm: 0.06263335156254471
    bias_mm: 0.06842052536085248
    dropout_p: 0.009237781632691622
nitinol:
  robot:
    latency_ms: 53.204258903861046
    noise_mm: 0.06263335156254471
    gravity:
    - -0.538647715826
    - 0.842531090367
    - 0.0
    id_mm: 1.7339821939356626
    depth_frac: 0.8198323727585376
    notch_h_mm: 0.7412554983980955
    r_mm: 0.8104703173972666
    E_MPa: 43581.794146448374
    plateau_load_MPa: 432.75663685053587
    plateau_unload_MPa: 156.1261852271855
    beta: 0.19190692757256334
    k_cable_N_per_mm: 229.52557400222324
    pretension_N: 0.3349074386060238
    cable_travel_mm: 3.426750759128481
  paths:
    circle:
      radius_mm: 2.043308038264513
      period_s: 30.869512055069208
    square:
      side_mm: 4.591581664979458
      period_s: 30.869512055069208
scene:
  gravity:
  - -0.598346247807
  - 0.801237647477
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 2.3066120706498623
      period_s: 66.5599787980318
    square:
      side_mm: 4.250977411866188
      period_s: 66.5599787980318
    'infinity':
      period_s: 66.5599787980318
baseline_kmoc:
  gain: 0.9195548219140619
  z_weight: 3.4351257607340813

# @package _global_
# Member e03 of the consistent twins by emulators, design point 97 of wave 1 (make consistent-emulated; docs/readings.md item 22).
# Written by the match: any stage runs on it with +member=e03.
consistent:
  member: e03
robot:
  params:
    disk_mm: 0.8056089952588081
    r_mm: 3.3013535167556256
    rod_d_mm: 1.1904739339835941
    E_rod_MPa: 1770.0535986572504
    k_cable_N_per_mm: 12.097586807526516
    pretension_N: 1.3051950726658106
    disk_g: 0.3948683594053241
    cable_travel_mm: 6.797097088769078
effects:
  params:
    latency_ms: 26.67112462222576
    backlash_mm: 0.19341273421421648
    capstan_mu: 0.08897814061492682
    noise_mm: 0.18141405144706368
    bias_mm: 0.07159972926601768
    dropout_p: 0.031192830251529816
nitinol:
  robot:
    latency_ms: 26.67112462222576
    noise_mm: 0.18141405144706368
    gravity:
    - -0.181837746133
    - 0.983328548391
    - 0.0
    id_mm: 1.7290592862293124
    depth_frac: 0.8153895073570311
    notch_h_mm: 0.5163793929852545
    r_mm: 0.808083483017981
    E_MPa: 55772.9890011251
    plateau_load_MPa: 411.6016214247793
    plateau_unload_MPa: 209.71710989251733
    beta: 0.18296315609477465
    k_cable_N_per_mm: 94.14217670183399
    pretension_N: 0.31624541208148005
    cable_travel_mm: 2.326889420580119
  paths:
    circle:
      radius_mm: 2.7200616598129272
      period_s: 74.27247580140829
    square:
      side_mm: 6.896353803575039
      period_s: 74.27247580140829
scene:
  gravity:
  - -0.248218427585
  - 0.968704089083
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 5.894221533089876
      period_s: 73.65103781223297
    square:
      side_mm: 11.098410040140152
      period_s: 73.65103781223297
    'infinity':
      period_s: 73.65103781223297
baseline_kmoc:
  gain: 0.9443585937842727
  z_weight: 2.502313304692507

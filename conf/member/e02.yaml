# @package _global_
# Member e02 of the consistent twins by emulators, design point 55 of wave 1 (make consistent-emulated; docs/readings.md item 22).
# Written by the match: any stage runs on it with +member=e02.
consistent:
  member: e02
robot:
  params:
    disk_mm: 0.8009024515748024
    r_mm: 3.2065883767791092
    rod_d_mm: 0.791746550053358
    E_rod_MPa: 1735.220451001078
    k_cable_N_per_mm: 1.3865391441904664
    pretension_N: 0.76788330078125
    disk_g: 0.06411945159734507
    cable_travel_mm: 5.515856659039855
effects:
  params:
    latency_ms: 68.85138479992747
    backlash_mm: 0.039856088235974314
    capstan_mu: 0.24918778575956824
    noise_mm: 0.1565496310591698
    bias_mm: 0.08125168606638909
    dropout_p: 0.03649033876135945
nitinol:
  robot:
    latency_ms: 68.85138479992747
    noise_mm: 0.1565496310591698
    gravity:
    - 0.003121412997
    - 0.999995128379
    - 0.0
    id_mm: 1.8354713269509375
    depth_frac: 0.8487312456127256
    notch_h_mm: 0.6856690850108862
    r_mm: 0.7300759692676365
    E_MPa: 52767.953500151634
    plateau_load_MPa: 408.6420450359583
    plateau_unload_MPa: 191.40475057065487
    beta: 0.08039954858832062
    k_cable_N_per_mm: 250.21788118831634
    pretension_N: 0.2563530817627907
    cable_travel_mm: 3.3345795584842564
  paths:
    circle:
      radius_mm: 2.418806565925479
      period_s: 68.8730408065021
    square:
      side_mm: 3.2253700345754623
      period_s: 68.8730408065021
scene:
  gravity:
  - 0.076966332891
  - 0.99703369231
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 4.262739695608616
      period_s: 79.4295216910541
    square:
      side_mm: 11.905327774584293
      period_s: 79.4295216910541
    'infinity':
      period_s: 79.4295216910541
baseline_kmoc:
  gain: 0.9793943085242063
  z_weight: 2.5535688810050488

# @package _global_
# Member m05 of the consistent twins, design point 34 of wave 5 (make consistent; docs/readings.md item 21).
# Written by the match: any stage runs on it with +member=m05.
consistent:
  member: m05
robot:
  params:
    disk_mm: 0.6582625952762261
    r_mm: 2.911053796242232
    rod_d_mm: 0.7016017957715666
    E_rod_MPa: 1427.480980337262
    k_cable_N_per_mm: 1.2931581570592385
    pretension_N: 1.102270006547602
    disk_g: 0.20714153437207058
    cable_travel_mm: 7.882009661217679
effects:
  params:
    latency_ms: 14.251012497527679
    backlash_mm: 0.056873054001292264
    capstan_mu: 0.07106050149553131
    noise_mm: 0.08074686512795674
    bias_mm: 0.060885461519963636
    dropout_p: 0.012890231856736246
nitinol:
  robot:
    latency_ms: 14.251012497527679
    noise_mm: 0.08074686512795674
    gravity:
    - -0.498767634606
    - 0.866735742121
    - 0.0
    id_mm: 1.7246676019745386
    depth_frac: 0.8090154197338856
    notch_h_mm: 0.5908647217227342
    r_mm: 0.8364285604234717
    E_MPa: 53076.145997312706
    plateau_load_MPa: 402.33252515003676
    plateau_unload_MPa: 224.68696353080713
    beta: 0.1885913055391098
    k_cable_N_per_mm: 154.62599348611994
    pretension_N: 0.6636520154802399
    cable_travel_mm: 2.6010040847836198
  paths:
    circle:
      radius_mm: 1.5454864744096994
      period_s: 78.08482872250136
    square:
      side_mm: 5.829186366418835
      period_s: 78.08482872250136
scene:
  gravity:
  - -0.055482200131
  - 0.998459676436
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 4.018724544414635
      period_s: 65.56982228532434
    square:
      side_mm: 9.67222303913702
      period_s: 65.56982228532434
    'infinity':
      period_s: 65.56982228532434
baseline_kmoc:
  gain: 0.4081353211684331
  z_weight: 2.1001086647203007

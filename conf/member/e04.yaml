# @package _global_
# Member e04 of the consistent twins by emulators, design point 51 of wave 1 (make consistent-emulated; docs/readings.md item 22).
# Written by the match: any stage runs on it with +member=e04.
consistent:
  member: e04
robot:
  params:
    disk_mm: 0.803900209069252
    r_mm: 3.471892723115161
    rod_d_mm: 1.026788643375039
    E_rod_MPa: 1604.2026743292809
    k_cable_N_per_mm: 10.174155254611202
    pretension_N: 1.3301452253945172
    disk_g: 0.49803975835264036
    cable_travel_mm: 5.798024740070105
effects:
  params:
    latency_ms: 7.442040648311377
    backlash_mm: 0.0788190189562738
    capstan_mu: 0.16950733084231617
    noise_mm: 0.19077979279682045
    bias_mm: 0.07801390858367085
    dropout_p: 0.04832582464441657
nitinol:
  robot:
    latency_ms: 7.442040648311377
    noise_mm: 0.19077979279682045
    gravity:
    - 0.515158326335
    - 0.857095034875
    - 0.0
    id_mm: 1.6328841901384294
    depth_frac: 0.840974902920425
    notch_h_mm: 0.7941779127344489
    r_mm: 0.7248263351153582
    E_MPa: 40416.90740734339
    plateau_load_MPa: 491.0302818287164
    plateau_unload_MPa: 193.35628570988774
    beta: 0.13556694951839748
    k_cable_N_per_mm: 56.007863210232614
    pretension_N: 0.5971409551799298
    cable_travel_mm: 2.658853007294238
  paths:
    circle:
      radius_mm: 3.3944836761802435
      period_s: 68.8331413269043
    square:
      side_mm: 3.7070354409515858
      period_s: 68.8331413269043
scene:
  gravity:
  - 0.284531366181
  - 0.958666731278
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 4.445983339101076
      period_s: 38.97114863619208
    square:
      side_mm: 7.69075021147728
      period_s: 38.97114863619208
    'infinity':
      period_s: 38.97114863619208
baseline_kmoc:
  gain: 0.28904892038553953
  z_weight: 2.714228641241789

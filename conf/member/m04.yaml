# @package _global_
# Member m04 of the consistent twins, design point 37 of wave 5 (make consistent; docs/readings.md item 21).
# Written by the match: any stage runs on it with +member=m04.
consistent:
  member: m04
robot:
  params:
    disk_mm: 0.6125359265907149
    r_mm: 3.4369890623530175
    rod_d_mm: 0.8418252727134017
    E_rod_MPa: 1511.2779655876136
    k_cable_N_per_mm: 0.6437684514183784
    pretension_N: 0.6368708288361318
    disk_g: 0.08607748100746793
    cable_travel_mm: 5.499407588919086
effects:
  params:
    latency_ms: 65.83411292088498
    backlash_mm: 0.1856547526831138
    capstan_mu: 0.17147140060310428
    noise_mm: 0.07422321976193973
    bias_mm: 0.026326772447888214
    dropout_p: 0.010806445167035814
nitinol:
  robot:
    latency_ms: 65.83411292088498
    noise_mm: 0.07422321976193973
    gravity:
    - -0.653606349818
    - 0.756834684378
    - 0.0
    id_mm: 1.7059506760483405
    depth_frac: 0.8061626775654006
    notch_h_mm: 0.6491595708082675
    r_mm: 0.7295629865911494
    E_MPa: 47854.62767894163
    plateau_load_MPa: 466.33392553131495
    plateau_unload_MPa: 167.68037279199262
    beta: 0.15930429469808005
    k_cable_N_per_mm: 115.77757227288092
    pretension_N: 0.3622473545933514
    cable_travel_mm: 3.211171277558483
  paths:
    circle:
      radius_mm: 3.0510112531483173
      period_s: 70.59295015018029
    square:
      side_mm: 4.370797231576812
      period_s: 70.59295015018029
scene:
  gravity:
  - 0.045098373969
  - 0.998982550731
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 3.6437415599770717
      period_s: 62.745680045336485
    square:
      side_mm: 4.294999802483128
      period_s: 62.745680045336485
    'infinity':
      period_s: 62.745680045336485
baseline_kmoc:
  gain: 0.7530124617393312
  z_weight: 2.5886741774942843

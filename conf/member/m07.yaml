# @package _global_
# Member m07 of the consistent twins, design point 22 of wave 1 (make consistent; docs/readings.md item 21).
# Written by the match: any stage runs on it with +member=m07.
consistent:
  member: m07
robot:
  params:
    disk_mm: 0.9740638591349124
    r_mm: 3.3503191163763404
    rod_d_mm: 0.8478706407360732
    E_rod_MPa: 1505.3939196281135
    k_cable_N_per_mm: 1.0117855574086736
    pretension_N: 1.0374343642033637
    disk_g: 0.05937484727134855
    cable_travel_mm: 7.818995044566691
effects:
  params:
    latency_ms: 99.29595747962594
    backlash_mm: 0.02038050202652812
    capstan_mu: 0.20344511214643718
    noise_mm: 0.151644330797717
    bias_mm: 0.06604534471407533
    dropout_p: 0.004172372864559293
nitinol:
  robot:
    latency_ms: 99.29595747962594
    noise_mm: 0.151644330797717
    gravity:
    - 0.315170033388
    - 0.949035220661
    - 0.0
    id_mm: 1.705564187746495
    depth_frac: 0.8159682196099312
    notch_h_mm: 0.662701395712793
    r_mm: 0.7225305671803652
    E_MPa: 53027.935568243265
    plateau_load_MPa: 407.2561377193779
    plateau_unload_MPa: 211.21645513921976
    beta: 0.0800537517759949
    k_cable_N_per_mm: 293.1786498391885
    pretension_N: 0.45669090598821643
    cable_travel_mm: 2.956219828594476
  paths:
    circle:
      radius_mm: 2.0383022390305996
      period_s: 31.781987883150578
    square:
      side_mm: 4.568368159234524
      period_s: 31.781987883150578
scene:
  gravity:
  - 0.392033976353
  - 0.919950738564
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 5.0743368268013
      period_s: 75.63964422792196
    square:
      side_mm: 10.181359477341175
      period_s: 75.63964422792196
    'infinity':
      period_s: 75.63964422792196
baseline_kmoc:
  gain: 0.9873504668939859
  z_weight: 2.283078297972679

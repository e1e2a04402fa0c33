# @package _global_
# Member m08 of the consistent twins, design point 67 of wave 1 (make consistent; docs/readings.md item 21).
# Written by the match: any stage runs on it with +member=m08.
consistent:
  member: m08
robot:
  params:
    disk_mm: 0.718625957518816
    r_mm: 2.773924672976136
    rod_d_mm: 0.9734618755057454
    E_rod_MPa: 1463.5400344617665
    k_cable_N_per_mm: 0.8156062335031077
    pretension_N: 1.1970199402421713
    disk_g: 0.2988683441676633
    cable_travel_mm: 5.494309077039361
effects:
  params:
    latency_ms: 0.49536069855093956
    backlash_mm: 0.042341025304049255
    capstan_mu: 0.1155255088582635
    noise_mm: 0.0567133913282305
    bias_mm: 0.05355464834719897
    dropout_p: 0.00568117811344564
nitinol:
  robot:
    latency_ms: 0.49536069855093956
    noise_mm: 0.0567133913282305
    gravity:
    - -0.66624759853
    - 0.745730606488
    - 0.0
    id_mm: 1.899833724834025
    depth_frac: 0.8273133756127209
    notch_h_mm: 0.5389177547767758
    r_mm: 0.762084777187556
    E_MPa: 40325.32198354602
    plateau_load_MPa: 535.9485467895865
    plateau_unload_MPa: 227.32529900968075
    beta: 0.18476394400931895
    k_cable_N_per_mm: 194.61165634007824
    pretension_N: 0.9724841997027398
    cable_travel_mm: 3.399417389649898
  paths:
    circle:
      radius_mm: 2.5810692813247442
      period_s: 26.146853882819414
    square:
      side_mm: 4.1318402253091335
      period_s: 26.146853882819414
scene:
  gravity:
  - 0.377303911107
  - 0.926089498193
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 3.550203360617161
      period_s: 26.979587748646736
    square:
      side_mm: 6.104567229747772
      period_s: 26.979587748646736
    'infinity':
      period_s: 26.979587748646736
baseline_kmoc:
  gain: 0.9416517524514347
  z_weight: 3.2606699727475643

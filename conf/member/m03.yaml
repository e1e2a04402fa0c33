# @package _global_
# Member m03 of the consistent twins, design point 21 of wave 5 (make consistent; docs/readings.md item 21).
# Written by the match: any stage runs on it with +member=m03.
consistent:
  member: m03
robot:
  params:
    disk_mm: 0.6332248271268415
    r_mm: 3.384824299567472
    rod_d_mm: 1.1320042531960084
    E_rod_MPa: 1432.1095189056493
    k_cable_N_per_mm: 2.25399890049712
    pretension_N: 0.6770554767675772
    disk_g: 0.0615155893463204
    cable_travel_mm: 6.432774193784201
effects:
  params:
    latency_ms: 6.179839988341686
    backlash_mm: 0.15038564764735202
    capstan_mu: 0.19170457812522795
    noise_mm: 0.19738001538499617
    bias_mm: 0.09204832075986559
    dropout_p: 0.020886922162929932
nitinol:
  robot:
    latency_ms: 6.179839988341686
    noise_mm: 0.19738001538499617
    gravity:
    - -0.700081346586
    - 0.714063098166
    - 0.0
    id_mm: 1.8935195407290564
    depth_frac: 0.829781826329267
    notch_h_mm: 0.5982670815145648
    r_mm: 0.8011675628296374
    E_MPa: 53552.88525994755
    plateau_load_MPa: 422.96944483248643
    plateau_unload_MPa: 240.88853225331044
    beta: 0.14210076912826608
    k_cable_N_per_mm: 45.04062789713439
    pretension_N: 0.30745170539965705
    cable_travel_mm: 3.2242051807279815
  paths:
    circle:
      radius_mm: 2.1955373641103506
      period_s: 28.72926688654858
    square:
      side_mm: 5.328046540932856
      period_s: 28.72926688654858
scene:
  gravity:
  - 0.283064793741
  - 0.959100788522
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 5.404883546538361
      period_s: 24.127799589186907
    square:
      side_mm: 4.636059431528711
      period_s: 24.127799589186907
    'infinity':
      period_s: 24.127799589186907
baseline_kmoc:
  gain: 0.6421607125090238
  z_weight: 1.5566941894728274

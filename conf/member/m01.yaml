# @package _global_
# Member m01 of the consistent twins, design point 40 of wave 3 (make consistent; docs/readings.md item 21).
# Written by the match: any stage runs on it with +member=m01.
consistent:
  member: m01
robot:
  params:
    disk_mm: 0.8210483945941364
    r_mm: 3.1980012435462357
    rod_d_mm: 0.7961471726186573
    E_rod_MPa: 1819.029811663916
    k_cable_N_per_mm: 10.265155752095337
    pretension_N: 1.7413712318857855
    disk_g: 0.1958730494587267
    cable_travel_mm: 6.671967252430041
effects:
  params:
    latency_ms: 31.13642381675347
    backlash_mm: 0.10287430158339006
    capstan_mu: 0.12668372520360813
    noise_mm: 0.10484841508753455
    bias_mm: 0.03915087573437917
    dropout_p: 0.02525211534004181
nitinol:
  robot:
    latency_ms: 31.13642381675347
    noise_mm: 0.10484841508753455
    gravity:
    - -0.210456507851
    - 0.977603221304
    - 0.0
    id_mm: 1.8599724888556335
    depth_frac: 0.8360835646744817
    notch_h_mm: 0.7436559629323841
    r_mm: 0.7484381634421251
    E_MPa: 47539.7365167737
    plateau_load_MPa: 480.5389143481056
    plateau_unload_MPa: 186.85467913746834
    beta: 0.097540669874677
    k_cable_N_per_mm: 52.744302564079995
    pretension_N: 0.7927320800231474
    cable_travel_mm: 2.455873855827892
  paths:
    circle:
      radius_mm: 2.018040858209133
      period_s: 35.295642943109776
    square:
      side_mm: 4.720770208211145
      period_s: 35.295642943109776
scene:
  gravity:
  - 0.276265908845
  - 0.961081238819
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 4.419811265140606
      period_s: 46.337135192006826
    square:
      side_mm: 8.785112231040284
      period_s: 46.337135192006826
    'infinity':
      period_s: 46.337135192006826
baseline_kmoc:
  gain: 0.7386554677525088
  z_weight: 2.895466225312565

# @package _global_
# Member m06 of the consistent twins, design point 9 of wave 1 (make consistent; docs/readings.md item 21).
# Written by the match: any stage runs on it with +member=m06.
consistent:
  member: m06
robot:
  params:
    disk_mm: 0.9557786107063293
    r_mm: 3.102691282518208
    rod_d_mm: 1.182515923678875
    E_rod_MPa: 1672.3239590413868
    k_cable_N_per_mm: 20.42856139808357
    pretension_N: 1.8452569735236466
    disk_g: 0.11502319940448703
    cable_travel_mm: 5.558559709228575
effects:
  params:
    latency_ms: 76.82928619906306
    backlash_mm: 0.16742233488708735
    capstan_mu: 0.20889125894755128
    noise_mm: 0.1938208257779479
    bias_mm: 0.03333826065063477
    dropout_p: 0.012012484809383751
nitinol:
  robot:
    latency_ms: 76.82928619906306
    noise_mm: 0.1938208257779479
    gravity:
    - -0.521939998142
    - 0.852982202827
    - 0.0
    id_mm: 1.7152984246611596
    depth_frac: 0.8026833083014936
    notch_h_mm: 0.6003836337476969
    r_mm: 0.8093160360120236
    E_MPa: 58893.760088831186
    plateau_load_MPa: 423.53668794967234
    plateau_unload_MPa: 208.33311369642615
    beta: 0.08792809871956707
    k_cable_N_per_mm: 57.14790098926395
    pretension_N: 0.985784137248993
    cable_travel_mm: 2.9229990384541455
  paths:
    circle:
      radius_mm: 3.447293922305107
      period_s: 24.786980729550123
    square:
      side_mm: 3.6742541268467903
      period_s: 24.786980729550123
scene:
  gravity:
  - -0.537570914296
  - 0.843218543501
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 5.126328818500042
      period_s: 21.33692154660821
    square:
      side_mm: 8.578107252717018
      period_s: 21.33692154660821
    'infinity':
      period_s: 21.33692154660821
baseline_kmoc:
  gain: 0.43024800531566143
  z_weight: 2.4569622315466404

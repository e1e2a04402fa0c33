# @package _global_
# Member m02 of the consistent twins, design point 9 of wave 4 (make consistent; docs/readings.md item 21).
# Written by the match: any stage runs on it with +member=m02.
consistent:
  member: m02
robot:
  params:
    disk_mm: 0.647886923381365
    r_mm: 3.2114061471400883
    rod_d_mm: 0.894690984673798
    E_rod_MPa: 1690.617825768989
    k_cable_N_per_mm: 1.9110530291791388
    pretension_N: 1.3779937013701677
    disk_g: 0.036164654720799765
    cable_travel_mm: 7.682885250628459
effects:
  params:
    latency_ms: 81.39622441096405
    backlash_mm: 0.0949047197134858
    capstan_mu: 0.09616166548130545
    noise_mm: 0.16735355317917172
    bias_mm: 0.06011020149155497
    dropout_p: 0.041139194584167274
nitinol:
  robot:
    latency_ms: 81.39622441096405
    noise_mm: 0.16735355317917172
    gravity:
    - 0.19492880187
    - 0.980817394932
    - 0.0
    id_mm: 1.6273686249336703
    depth_frac: 0.8404306028182057
    notch_h_mm: 0.5687024985706622
    r_mm: 0.8272918132806826
    E_MPa: 48099.024556577206
    plateau_load_MPa: 476.42009150694247
    plateau_unload_MPa: 234.44874491542578
    beta: 0.1864783983550899
    k_cable_N_per_mm: 280.68445911778565
    pretension_N: 0.4535501610131345
    cable_travel_mm: 3.3916187529009654
  paths:
    circle:
      radius_mm: 3.484324438497424
      period_s: 48.252508583587826
    square:
      side_mm: 6.2532445406082555
      period_s: 48.252508583587826
scene:
  gravity:
  - 0.216966695026
  - 0.976179006765
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 3.9093944995379992
      period_s: 52.03183155506849
    square:
      side_mm: 10.632074284129219
      period_s: 52.03183155506849
    'infinity':
      period_s: 52.03183155506849
baseline_kmoc:
  gain: 0.4756075624384671
  z_weight: 3.0972732691203793

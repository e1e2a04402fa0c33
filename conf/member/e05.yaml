# @package _global_
# Member e05 of the consistent twins by emulators, design point 92 of wave 1 (make consistent-emulated; docs/readings.md item 22).
# Written by the match: any stage runs on it with +member=e05.
consistent:
  member: e05
robot:
  params:
    disk_mm: 0.9554787062108516
    r_mm: 3.25853821542114
    rod_d_mm: 0.7434197559952735
    E_rod_MPa: 1707.909251190722
    k_cable_N_per_mm: 2.5723575751225294
    pretension_N: 1.6742104175500572
    disk_g: 0.06338911821232165
    cable_travel_mm: 6.509305505082011
effects:
  params:
    latency_ms: 84.70600210130215
    backlash_mm: 0.16920679429545998
    capstan_mu: 0.11369399968534709
    noise_mm: 0.12795772273093464
    bias_mm: 0.03863954283297062
    dropout_p: 0.043522640317678454
nitinol:
  robot:
    latency_ms: 84.70600210130215
    noise_mm: 0.12795772273093464
    gravity:
    - 0.503879028293
    - 0.863774232567
    - 0.0
    id_mm: 1.8757238847203552
    depth_frac: 0.8487050410360097
    notch_h_mm: 0.7899164215661586
    r_mm: 0.7366734744980931
    E_MPa: 46112.84712329507
    plateau_load_MPa: 479.6228780411184
    plateau_unload_MPa: 214.63734386488795
    beta: 0.18571551814675336
    k_cable_N_per_mm: 108.50753876878001
    pretension_N: 0.6439061895012856
    cable_travel_mm: 2.286645867396146
  paths:
    circle:
      radius_mm: 2.519846271723509
      period_s: 23.90340218320489
    square:
      side_mm: 6.747017104178667
      period_s: 23.90340218320489
scene:
  gravity:
  - -0.458375466113
  - 0.888758646689
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 4.739215016365051
      period_s: 48.379726093262434
    square:
      side_mm: 10.757799483835697
      period_s: 48.379726093262434
    'infinity':
      period_s: 48.379726093262434
baseline_kmoc:
  gain: 0.7082425320986658
  z_weight: 3.831752322614193

# @package _global_
# Member e08 of the consistent twins by emulators, design point 90 of wave 2 (make consistent-emulated; docs/readings.md item 22).
# Written by the match: any stage runs on it with +member=e08.
consistent:
  member: e08
robot:
  params:
    disk_mm: 0.8751125067472458
    r_mm: 3.4687591674737632
    rod_d_mm: 0.9791396733373403
    E_rod_MPa: 1421.0162517614663
    k_cable_N_per_mm: 29.094475425593895
    pretension_N: 0.8065987653099
    disk_g: 0.03710135072997892
    cable_travel_mm: 6.89095819927752
effects:
  params:
    latency_ms: 68.42215554788709
    backlash_mm: 0.043362110927700995
    capstan_mu: 0.22748340778052806
    noise_mm: 0.1454155506566167
    bias_mm: 0.03620497444644571
    dropout_p: 0.012776272324845196
nitinol:
  robot:
    latency_ms: 68.42215554788709
    noise_mm: 0.1454155506566167
    gravity:
    - 0.268167053478
    - 0.963372426131
    - 0.0
    id_mm: 1.8434286233037709
    depth_frac: 0.8131651148200035
    notch_h_mm: 0.5588236209005117
    r_mm: 0.7550296414177864
    E_MPa: 56403.73349189758
    plateau_load_MPa: 484.1741676442325
    plateau_unload_MPa: 213.7365223839879
    beta: 0.17759393118321898
    k_cable_N_per_mm: 92.61849093634304
    pretension_N: 0.6181465968489648
    cable_travel_mm: 2.646198385860771
  paths:
    circle:
      radius_mm: 3.3775099758058786
      period_s: 78.6808431148529
    square:
      side_mm: 4.403877481818199
      period_s: 78.6808431148529
scene:
  gravity:
  - -0.535205739128
  - 0.844721739276
  - 0.0
trajectory:
  paths:
    circle:
      radius_mm: 4.041166376322508
      period_s: 24.802656173706055
    square:
      side_mm: 4.139637775719166
      period_s: 24.802656173706055
    'infinity':
      period_s: 24.802656173706055
baseline_kmoc:
  gain: 0.8324148117098957
  z_weight: 3.4004852771759033

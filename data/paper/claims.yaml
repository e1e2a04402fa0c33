# Every checkable statement of the paper, once: the rows of the claims table
# (figures/claims.csv, the claims section of figures/results.md). docs/readings.md items 12,
# 13, 15 and 16-19 define the measures and rules; pipeline/results/claim_checks.py computes them.
#
#   id:        the statement's name in this file
#   claim:     the table's row name; {field}s are filled from each item of `each`
#   quote, section, figure: where the paper says it
#   stage:     the stage whose runs it reads
#   measure:   what is measured, in words
#   rule:      how the verdict is judged (readings item 12 and 15):
#              margin      the per-seed margin's t-interval against 0 (A beats B, a threshold)
#              within      the per-seed values' t-interval against a band [lo, hi]
#              exact       a deterministic comparison (no seeds)
#   check:     the function of pipeline.results.claim_checks.CHECKS; args: its arguments
#   each:      one row per item (merged into args, and into the claim's {fields})
#   readings:  second readings of the same statement: sensitivity rows beside it, never
#              counted (same fields as a claim, without quote)
#   counted:   claim (the headline counts it; the default), summary (reported beside) or
#              no_verdict (its measure shown, no verdict here, nor on its readings: item 10)
#   kmoc:      on a second reading of a KMOC-dependent statement, the KMOC reading it runs
#              (2d, open; docs/readings.md items 14 and 16); the headline is counted
#              again under each, that row standing for its primary
#   significant: where the quote says "significantly", the smallest relative effect the
#              word implies (docs/readings.md item 12), judged in the column `significant`
claims:
  - id: sim_stabilises
    claim: "sim_train: MADQN's return stabilises around episodes 60-70"
    quote: "In MADQN, training stabilized around episodes 60-70"
    section: III
    figure: fig04_rewards
    stage: sim_train
    measure: stabilisation episode of the summed return's trailing mean (readings item 13)
    rule: within
    check: stable_episode
    args: {stage: sim_train, controller: madqn, band: [52, 81]}
    readings:  # the rule's own band (readings item 13: 0.1 of the trailing mean's range)
      - claim: "sim_train: MADQN's return stabilises around episodes 60-70 (band 0.05)"
        measure: the stabilisation episode with half the band
        rule: within
        check: stable_episode
        args: {stage: sim_train, controller: madqn, band: [52, 81], stable_band: 0.05}
      - claim: "sim_train: MADQN's return stabilises around episodes 60-70 (band 0.2)"
        measure: the stabilisation episode with twice the band
        rule: within
        check: stable_episode
        args: {stage: sim_train, controller: madqn, band: [52, 81], stable_band: 0.2}

  - id: sim_unsatisfactory
    claim: "sim_train: the single agent's return is unsatisfactory at 100 episodes"
    quote: "the single-agent DQN shows unsatisfactory performance even at 100 episodes"
    section: III
    figure: fig04_rewards
    stage: sim_train
    measure: final trailing return, MADQN's (summed over its agents) minus the single agent's
    rule: margin
    check: final_return
    args: {stage: sim_train}
    readings:
      - claim: "sim_train: MADQN converges within 100 episodes, single DQN does not"
        measure: per seed, the smaller of 0.35 mm minus MADQN's and the single agent's minus
          0.35 mm, of the 10-episode rolling error at the last episode (readings item 17)
        rule: margin
        check: convergence
        args: {stage: sim_train}

  - id: sim_oscillates
    claim: "sim_train: the single agent's return oscillates more than MADQN's"
    quote: "The reward function of the single agent also oscillates much more than that for
      each of the two agents of MADQN with larger standard deviation"
    section: III
    figure: fig04_rewards
    stage: sim_train
    measure: the across-seed standard deviation of the return, averaged over the episodes,
      the single agent's minus the larger of MADQN's two agents' (each agent's own
      reward), per seed by the jackknife over seeds (readings item 19)
    rule: margin
    check: return_sd
    args: {stage: sim_train}
    readings:
      - claim: "sim_train: the single agent's return spreads more about its trailing mean"
        measure: spread of the summed return about its trailing mean, single minus MADQN
        rule: margin
        check: return_spread
        args: {stage: sim_train}

  - id: sim_fewer_steps
    claim: "sim_train: MADQN needs fewer steps than single DQN"
    quote: "The training time of MADQN is significantly shorter than the single-agent DQN"
    section: III
    figure: fig04_rewards
    stage: sim_train
    measure: total control steps over the 100 episodes, single minus MADQN
    significant: 0.1  # "significant(ly)": at least 10 % of the worse arm (item 12)
    rule: margin
    check: fewer_steps
    args: {stage: sim_train, unit: steps}
    readings:
      - claim: "sim_train: MADQN needs less measured compute than single DQN"
        measure: measured compute minutes over the 100 episodes, single minus MADQN
        rule: margin
        check: fewer_steps
        args: {stage: sim_train, unit: compute}

  - id: hw_converges
    claim: "hw_train: MADQN converges within 100 episodes, single DQN does not"
    quote: "single-agent DQN could not converge within 100 episodes in contrast to MADQN"
    section: IV-B
    figure: fig06_hw_training
    stage: hw_train
    measure: per seed, the smaller of 0.35 mm minus MADQN's and the single agent's minus
      0.35 mm, of the 10-episode rolling error at episode 100 (readings item 17)
    rule: margin
    check: convergence
    args: {stage: hw_train}
    readings:
      - claim: "hw_train: MADQN converges within 100 episodes (under 0.25 mm), single DQN does not"
        measure: the same with the band at Section IV-B's 0.25 mm level
        rule: margin
        check: convergence
        args: {stage: hw_train, below_mm: 0.25}
      - claim: "hw_train: MADQN converges within 100 episodes (under 0.5 mm), single DQN does not"
        measure: the same with a 0.5 mm band
        rule: margin
        check: convergence
        args: {stage: hw_train, below_mm: 0.5}
      - claim: "hw_train: MADQN arrives by episode 100, single DQN does not"
        measure: per seed, the smaller of MADQN's and 1 minus the single agent's fraction
          of the last 10 episodes ended by arrival, minus 1/2
        rule: margin
        check: convergence
        args: {stage: hw_train, by: arrival}

  - id: hw_faster
    claim: "hw_train: MADQN converges in fewer episodes than single DQN"
    quote: "MADQN converged faster"
    section: IV-B
    figure: fig06_hw_training
    stage: hw_train
    measure: per seed, the single agent's convergence episode minus MADQN's, a seed that
      does not converge counted at the episodes run + 1 (readings item 17)
    rule: margin
    check: faster
    args: {stage: hw_train}

  - id: hw_third
    claim: "hw_train: MADQN trains in a third of the single agent's time"
    quote: "single-agent DQN used 150 minutes to train for 100 episodes while MADQN used a
      third of the time (50 minutes)"
    section: IV-B
    figure: fig06_hw_training
    stage: hw_train
    measure: per-seed ratio of the single agent's control steps to MADQN's (readings item 10);
      shown without verdict, as the control-time rows (the paper's minutes are robot wall
      clock of which 100 episodes of at most 200 steps at 20 Hz fill at most 16.7 min)
    counted: no_verdict
    rule: within
    check: time_ratio
    args: {stage: hw_train, unit: steps, band: [2.4, 3.75]}
    readings:
      - claim: "hw_train: MADQN trains in a third of the single agent's measured compute"
        measure: per-seed ratio of the measured compute minutes
        rule: within
        check: time_ratio
        args: {stage: hw_train, unit: compute, band: [2.4, 3.75]}

  - id: hw_fewer_steps
    claim: "hw_train: MADQN needs fewer steps than single DQN"
    quote: "used significantly less iteration numbers per episode"
    section: IV-B
    figure: fig06_hw_training
    stage: hw_train
    measure: total control steps over the 100 episodes, single minus MADQN
    significant: 0.1  # "significant(ly)": at least 10 % of the worse arm (item 12)
    rule: margin
    check: fewer_steps
    args: {stage: hw_train, unit: steps}

  - id: shield_rms
    claim: "shielding lowers the {shape} RMS"
    quote: "shielding led to significant RMS error reduction ... Shielding improved the
      accuracy as it constrained the motor movement in real-time based on the actual
      tracking condition"
    section: IV-C
    figure: fig07_trajectory
    stage: trajectory
    measure: tracked RMS error, unshielded minus shielded
    significant: 0.1  # "significant(ly)": at least 10 % of the worse arm (item 12)
    rule: margin
    check: less
    args: {stage: trajectory, metric: track_rms, better: "{shape}/shield",
           worse: "{shape}/no_shield"}
    each: [{shape: circle}, {shape: square}, {shape: infinity}]

  - id: shield_overshoot
    claim: "shielding dampens the {shape} overshoot"
    quote: "This dampened overshoot and oscillation amplitude, allowing smoother trajectories"
    section: IV-C
    figure: fig07_trajectory
    stage: trajectory
    measure: maximum tracked error, unshielded minus shielded (same path, same duration)
    rule: margin
    check: less
    args: {stage: trajectory, metric: track_max, better: "{shape}/shield",
           worse: "{shape}/no_shield"}
    each: [{shape: circle}, {shape: square}, {shape: infinity}]

  - id: shield_babbling
    claim: "shielding decreases the babbling at the start of the {shape}"
    quote: "Shielding also helped decrease the babbling motion during initialization"
    section: IV-C
    figure: fig07_trajectory
    stage: trajectory
    measure: sign reversals of the applied cable steps per step over the first 40 steps of
      the run (readings item 18), unshielded minus shielded
    rule: margin
    check: babbling
    args: {stage: trajectory, better: "{shape}/shield", worse: "{shape}/no_shield",
           first_steps: 40}
    each: [{shape: circle}, {shape: square}, {shape: infinity}]

  - id: submillimetre
    claim: "every shielded RMS < 1 mm"
    quote: "Shielded MADQN enabled the robot to perform point and trajectory tracking with
      submillimeter root mean square errors under external loads, soft obstacles, and rigid
      collision"
    section: Abstract
    figure: fig_reproduced_vs_reported
    stage: trajectory, payload, foam, collision, nitinol
    measure: per seed, 1 mm minus that seed's largest RMS over every shielded MADQN condition
      (readings item 17)
    rule: margin
    check: submillimetre
    args: {threshold_mm: 1.0}

  - id: payload_success
    claim: "payload success rate rises with online steps at {grams} g"
    quote: "success was defined as reaching the target position within a threshold of
      0.35 mm ... illustrates the success rate as a function of the online training steps"
    section: IV-D
    figure: fig08_payload_point
    stage: payload
    measure: per seed, the fraction of episodes ending within 0.35 mm over the second half
      of the episodes minus over the first half (readings item 18)
    rule: margin
    check: success_rises
    args: {stage: payload, condition: "point/{grams}g", threshold_mm: 0.35}
    each: [{grams: 0}, {grams: 10}, {grams: 30}]
    readings:
      - claim: "payload point RMS < 0.35 mm at {grams} g"
        measure: 0.35 mm minus the point RMS over the episodes
        rule: margin
        check: below
        args: {stage: payload, metric: point_rms, condition: "point/{grams}g",
               threshold_mm: 0.35}

  - id: payload_improves
    claim: "payload point tracking improves with online steps at {grams} g"
    quote: "subsequently shows the improvement with time in the tracking
      performance in terms of the rolling average error, as the robot kept repeating the
      step tracking action"
    section: IV-D
    figure: fig08_payload_point
    stage: payload
    measure: mean episode error of the first 5 episodes minus that of the last 5
    rule: margin
    check: improves
    args: {stage: payload, condition: "point/{grams}g", episodes: 5}
    each: [{grams: 0}, {grams: 10}, {grams: 30}]

  - id: payload_kmoc
    claim: "MADQN beats KMOC: payload {shape}"
    quote: "the performance of MADQN ... was better than KMOC"
    section: IV-D
    figure: fig09_payload_trajectory
    stage: payload
    measure: tracked RMS at 30 g, KMOC minus MADQN
    rule: margin
    check: less
    args: {stage: payload, metric: track_rms, better: "{shape}/madqn", worse: "{shape}/kmoc"}
    each: [{shape: circle}, {shape: square}]
    readings:  # every KMOC reading (readings item 16)
      - claim: "MADQN beats KMOC (the 2-D loop): payload {shape}"
        measure: tracked RMS at 30 g, KMOC (the 2-D loop) minus MADQN
        kmoc: 2d
        rule: margin
        check: less
        args: {stage: payload, metric: track_rms, better: "{shape}/madqn",
               worse: "{shape}/kmoc_2d"}
      - claim: "MADQN beats KMOC (open-loop): payload {shape}"
        measure: tracked RMS at 30 g, KMOC (open-loop) minus MADQN
        kmoc: open
        rule: margin
        check: less
        args: {stage: payload, metric: track_rms, better: "{shape}/madqn",
               worse: "{shape}/kmoc_open"}

  - id: nitinol_kmoc
    claim: "MADQN beats KMOC: nitinol {shape}"
    quote: "MADQN achieved tracking accuracy with significantly lower RMS errors compared to
      the kinematics-based controller"
    section: IV-G
    figure: fig12_nitinol
    stage: nitinol
    measure: tracked RMS under 10 g, KMOC minus MADQN
    significant: 0.1  # "significant(ly)": at least 10 % of the worse arm (item 12)
    rule: margin
    check: less
    args: {stage: nitinol, metric: track_rms, better: "{shape}/madqn", worse: "{shape}/kmoc"}
    each: [{shape: circle}, {shape: square}]
    readings:  # every KMOC reading (readings item 16)
      - claim: "MADQN beats KMOC (the 2-D loop): nitinol {shape}"
        measure: tracked RMS under 10 g, KMOC (the 2-D loop) minus MADQN
        kmoc: 2d
        rule: margin
        check: less
        args: {stage: nitinol, metric: track_rms, better: "{shape}/madqn",
               worse: "{shape}/kmoc_2d"}
      - claim: "MADQN beats KMOC (open-loop): nitinol {shape}"
        measure: tracked RMS under 10 g, KMOC (open-loop) minus MADQN
        kmoc: open
        rule: margin
        check: less
        args: {stage: nitinol, metric: track_rms, better: "{shape}/madqn",
               worse: "{shape}/kmoc_open"}

  - id: nitinol_larger
    claim: "MADQN's advantage over KMOC is larger on the nitinol tube: {shape}"
    quote: "The superior performance of MADQN over the kinematics-based controller was even
      more significant than that demonstrated in the 3D printed robot"
    section: IV-G
    figure: fig12_nitinol
    stage: nitinol, payload
    measure: log(KMOC RMS / MADQN RMS) on the nitinol tube minus on the nylon robot at 30 g
    rule: margin
    check: larger_advantage
    args: {shape: "{shape}", scale: log, kmoc: kmoc}
    each: [{shape: circle}, {shape: square}]
    readings:
      - claim: "MADQN's advantage over KMOC in mm is larger on the nitinol tube: {shape}"
        measure: (KMOC RMS - MADQN RMS) on the nitinol tube minus on the nylon robot, mm
        rule: margin
        check: larger_advantage
        args: {shape: "{shape}", scale: mm}
      - claim: "MADQN's advantage over KMOC (the 2-D loop) is larger on the nitinol tube: {shape}"
        measure: the same log ratio with KMOC (the 2-D loop) (readings item 16)
        kmoc: 2d
        rule: margin
        check: larger_advantage
        args: {shape: "{shape}", scale: log, kmoc: kmoc_2d}
      - claim: "MADQN's advantage over KMOC (open-loop) is larger on the nitinol tube: {shape}"
        measure: the same log ratio with KMOC (open-loop) (readings item 16)
        kmoc: open
        rule: margin
        check: larger_advantage
        args: {shape: "{shape}", scale: log, kmoc: kmoc_open}

  - id: foam_decline
    claim: "foam: the (10, 16) error declines over the repeats"
    quote: "the maximum tracking error of 0.90 mm occurred at the beginning of the
      experiment but consistently declined with the number of training steps"
    section: IV-E
    figure: fig10_foam
    stage: foam
    measure: minus the least-squares slope of the shielded episode error over the repeats
    rule: margin
    check: declines
    args: {stage: foam, condition: "point/10,16/shield"}

  - id: foam_shield_points
    claim: "shielding lowers the foam point RMS at ({point})"
    quote: "Generally, shielding offers significant improvement in the performance under
      soft disturbance"
    section: IV-E
    figure: fig10_foam
    stage: foam
    measure: point RMS over the repeats, unshielded minus shielded
    significant: 0.1  # "significant(ly)": at least 10 % of the worse arm (item 12)
    rule: margin
    check: less
    args: {stage: foam, metric: point_rms, better: "point/{point}/shield",
           worse: "point/{point}/no_shield"}
    each: [{point: "0,8"}, {point: "0,16"}, {point: "10,16"}]

  - id: foam_line_kmoc
    claim: "shielded MADQN beats kmoc: foam line {line}"
    quote: "MADQN with shielding achieved the best performance ... again confirming the
      superiority of MADQN over the kinematics model-based control"
    section: IV-E
    figure: fig10_foam
    stage: foam
    measure: tracked RMS, KMOC minus shielded MADQN
    rule: margin
    check: less
    args: {stage: foam, metric: track_rms, better: "line/{line}/madqn_shield",
           worse: "line/{line}/kmoc"}
    each: [{line: y10}, {line: y12}]
    readings:  # every KMOC reading (readings item 16)
      - claim: "shielded MADQN beats KMOC (the 2-D loop): foam line {line}"
        measure: tracked RMS, KMOC (the 2-D loop) minus shielded MADQN
        kmoc: 2d
        rule: margin
        check: less
        args: {stage: foam, metric: track_rms, better: "line/{line}/madqn_shield",
               worse: "line/{line}/kmoc_2d"}
      - claim: "shielded MADQN beats KMOC (open-loop): foam line {line}"
        measure: tracked RMS, KMOC (open-loop) minus shielded MADQN
        kmoc: open
        rule: margin
        check: less
        args: {stage: foam, metric: track_rms, better: "line/{line}/madqn_shield",
               worse: "line/{line}/kmoc_open"}

  - id: foam_line_shield
    claim: "shielded MADQN beats madqn_no_shield: foam line {line}"
    quote: "MADQN with shielding achieved the best performance"
    section: IV-E
    figure: fig10_foam
    stage: foam
    measure: tracked RMS, unshielded minus shielded MADQN
    rule: margin
    check: less
    args: {stage: foam, metric: track_rms, better: "line/{line}/madqn_shield",
           worse: "line/{line}/madqn_no_shield"}
    each: [{line: y10}, {line: y12}]

  - id: contact_submillimetre
    claim: "error during rod contact {contact} < 1 mm"
    quote: "the tracking error remained in the sub-millimeter zone despite the 2N disturbance"
    section: IV-F
    figure: fig11_collision
    stage: collision
    measure: 1 mm minus the maximum error during the contact
    rule: margin
    check: contact
    args: {contact: "{contact}", threshold_mm: 1.0}
    each: [{contact: 1}, {contact: 2}]

  - id: contact_recovers
    claim: "tracking recovers after rod contact {contact}"
    quote: "help the continuum manipulator accommodate and recover from the influence of
      external disturbances"
    section: IV-F
    figure: fig11_collision
    stage: collision
    measure: tracked RMS during the contact minus over the 20 s after the rod recedes
    rule: margin
    check: recovers
    args: {contact: "{contact}", after_s: 20.0}
    each: [{contact: 1}, {contact: 2}]

  - id: dof_coupling
    claim: "the two DoFs are weakly coupled (each cable moves its own axis most)"
    quote: "The error caused by agent 2 in the y direction will not affect the performance of
      agent 1 due to the small correlation between the two DoFs in the continuum robot"
    section: II-C
    figure: fig_jacobian
    stage: jacobian
    measure: 1 minus the largest cross-coupling ratio of the unloaded twin's tip Jacobian
    rule: exact
    check: coupling
    args: {payload_g: 0}

  - id: k_arrival
    claim: "shield: a larger K needs more steps to arrive"
    quote: "If K is too large, more steps are needed to arrive to the target position as the
      actively adjusted safe actions are smaller than those in the original action set"
    section: II-C
    figure: fig_shield_sensitivity
    stage: shield_sweep
    measure: lead-in steps at the grid's largest K minus at its smallest (beta 0.1)
    rule: margin
    check: k_tradeoff
    args: {beta: 0.1, what: arrival}

  - id: k_oscillation
    claim: "shield: a smaller K oscillates more near the target"
    quote: "If K is too small, there is serious oscillation when the robot tip is close to
      the target position"
    section: II-C
    figure: fig_shield_sensitivity
    stage: shield_sweep
    measure: RMS of the tip's second difference over the path at the smallest K minus at
      the largest (beta 0.1)
    rule: margin
    check: k_tradeoff
    args: {beta: 0.1, what: oscillation}

  - id: hw_rolling_level
    claim: "hw_train: MADQN's rolling error reaches around 0.25 mm after 100 episodes"
    quote: "the rolling average tracking error for MADQN gradually decreased to around
      0.25 mm after 100 episodes"
    section: IV-B
    figure: fig06_hw_training
    stage: hw_train
    measure: per seed, the 10-episode rolling mean of the episode error at episode 100
      (readings item 15), against 0.25 mm x 0.8 and x 1.25
    rule: within
    check: rolling_level
    args: {stage: hw_train, controller: madqn, episode: 100, band: [0.2, 0.3125]}

  - id: hw_rolling_decreases
    claim: "hw_train: MADQN's rolling error decreases over the 100 episodes"
    quote: "the rolling average tracking error for MADQN gradually decreased"
    section: IV-B
    figure: fig06_hw_training
    stage: hw_train
    measure: per seed, the 10-episode rolling error at episode 10 minus at episode 100
      (readings item 15)
    rule: margin
    check: rolling_decreases
    args: {stage: hw_train, controller: madqn, episode: 100}

  - id: shield_smoother
    claim: "shielding smooths the {shape} trajectory"
    quote: "This dampened overshoot and oscillation amplitude, allowing smoother trajectories"
    section: IV-C
    figure: fig07_trajectory
    stage: trajectory
    measure: RMS of the tip's second difference over the tracked path, unshielded minus
      shielded (readings item 15)
    rule: margin
    check: smoother
    args: {stage: trajectory, better: "{shape}/shield", worse: "{shape}/no_shield"}
    each: [{shape: circle}, {shape: square}, {shape: infinity}]

  - id: foam_2d_steady
    claim: "foam: the 2-D target ({point}) error is steady over the repeats"
    quote: "As for 2D targets, (x=0 mm,y=8 mm) and (x=0 mm,y=16 mm), tracking errors were
      steady throughout the 20 steps"
    section: IV-E
    figure: fig10_foam
    stage: foam
    measure: the least-squares slope of the shielded episode error over the repeats times
      the repeats less one, mm, against the tracker's 0.1 mm (readings item 15)
    rule: within
    check: steady
    args: {stage: foam, condition: "point/{point}/shield", band_mm: [-0.1, 0.1]}
    each: [{point: "0,8"}, {point: "0,16"}]

  - id: load_deforms
    claim: "the manipulator deforms under the 30 g payload (twin)"
    quote: "In fact, the manipulator was deformed upon the addition of the weights"
    section: IV-D
    figure: fig_jacobian
    stage: jacobian
    measure: median over the probed pulls of the tip's distance from the CC surface at
      30 g minus at 0 g, noiseless twin (readings item 15)
    rule: exact
    check: under_load
    args: {column: surface_error_mm, payload_g: 30}

  - id: load_jacobian
    claim: "the CC Jacobian is less accurate under the 30 g payload (twin)"
    quote: "the inaccuracy of the analytical Jacobian model developed under the constant
      curvature assumption in capturing the robot motion under a large external payload"
    section: IV-D
    figure: fig_jacobian
    stage: jacobian
    measure: median over the probed pulls of the CC Jacobian's relative error at 30 g minus
      at 0 g, noiseless twin (readings item 15)
    rule: exact
    check: under_load
    args: {column: jacobian_error, payload_g: 30}

  - id: every_path
    claim: "a policy trained on one target tracks every path"
    quote: "It is worth noting that the robot does not have to be trained on the full
      workspace to learn to move towards the target due to the states being the relative
      distance"
    section: III
    figure: fig_reproduced_vs_reported
    stage: trajectory, payload, foam, collision, nitinol
    measure: per seed, log 3 minus the log of its largest ratio of RMS on a tracked MADQN
      path to the median seed's on that path (readings item 15)
    rule: margin
    check: every_path
    args: {factor: 3.0}

  - id: factor_two
    claim: "every reproduced RMS and maximum within a factor of 2 of the reported value"
    quote: "(this project's summary of the reported numbers, not a statement of the paper)"
    section: "-"
    figure: fig_reproduced_vs_reported
    stage: tables
    measure: the reproduced / reported ratio of every RMS and maximum row
    rule: summary
    check: factor_two
    args: {}
    counted: summary

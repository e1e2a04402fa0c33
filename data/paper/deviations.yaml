# What honestly does not reproduce on the twin, and why (measured at 5 seeds; see README, Results).
# Number entries: {experiment, condition, metric, reason}; fields are shell-style patterns.
# Claim entries: {claim: <start of the claim's text>, reason}.
# Each reason names the reading (docs/readings.md) or the assumption (docs/models.md) it
# depends on; figures/robustness.csv shows how each claim moves with each assumption.
# The tables show these reasons; tests/test_paper.py skips the listed items with them.
# The numbers in the reasons are the run's: tests/test_doc_numbers.py reads each from the
# tables (figures/results.csv, claims.csv, data/results/per_seed.csv) and fails when one
# disagrees; a reason keeps its words, its numbers follow the run.

- experiment: payload
  condition: "*/kmoc"
  metric: rms
  reason: >-
    reading of KMOC (readings item 14): the 3-D least-squares step settles where
    J_cc^T W e = 0; under 30 g the twin's tip lies off the CC surface (fig_jacobian b),
    yet KMOC tracks at 0.23-0.24 mm (paper 0.53-0.68 mm): the twin's payload moves its
    surface less than the paper's robot did. The open-loop CC inverse (kmoc_open, beside
    it) misses by 2.2-2.3 mm, 3-4x the paper: the paper's KMOC lies between the two

- experiment: nitinol
  condition: "*/kmoc"
  metric: rms
  reason: >-
    reading of KMOC (readings item 14) on the tube (models.md, nitinol; the map's
    nitinol_E_MPa points, 40 and 60 GPa): the 3-D step follows the circle at 0.61 mm and
    the square at 0.52 mm (paper 1.22 and 2.14 mm), worse than MADQN (0.38-0.97 mm) as
    the paper finds, but by less (on the square inconclusive: seed 1's policy misses it); the open-loop CC inverse misses both by 3.9-4.0 mm

- experiment: nitinol
  condition: "square/madqn"
  metric: rms
  reason: >-
    one seed's policy misses the path: seed 1, trained on the tube's one target as the
    paper trains, tracks the circle but not the square (figures/results.md, seeds that
    fail a path; readings item 17); the other four seeds track the square as the paper's
    robot did. The seed mean carries that one policy's hole

- claim: "every shielded RMS < 1 mm"
  reason: >-
    the nitinol square's seed 1 (see the nitinol square/madqn row): its policy misses the
    square, so that seed's largest shielded RMS is over 1 mm and the interval straddles
    the threshold; every other condition and seed stays under 1 mm

- claim: "MADQN beats KMOC: nitinol square"
  reason: >-
    the nitinol square's seed 1 (see the nitinol square/madqn row): four seeds beat KMOC
    there, the fifth's policy misses the square, so the interval straddles zero

- claim: "MADQN's advantage over KMOC is larger on the nitinol tube: square"
  reason: >-
    the nitinol square's seed 1 (see the nitinol square/madqn row): with its policy's
    miss the tube's seed-mean advantage is not larger than the nylon robot's

- claim: "sim_train: MADQN converges"
  reason: >-
    readings items 2, 4 and 13 (8-output single agent; convergence as the rolling mean of
    the episode's last-10-step error staying under 0.35 mm): on the CC lattice no action
    leaves an axis still for MADQN, so at the target it alternates between the one
    lattice point within 0.25 mm and its neighbours, ending 92 % of episodes 91-100 early
    but with a tail error of 0.42 mm; the single agent can hold one axis and settles at
    0.31 mm. The paper reads its simulation off the reward curves (Fig. 4): by those,
    MADQN's summed return ends higher and spreads less than the single agent's (the two
    return claims hold)

- claim: "sim_train: MADQN's return stabilises"
  reason: >-
    reading item 13 (the summed return's 10-episode trailing mean within 10 % of its
    range of its final level): on the CC simulator MADQN's return settles by episode 24
    (interval 22-26 over 5 seeds), the paper's by 60-70: it settles earlier, not later.
    The paper's simulator is not described beyond the CC model, so the learning speed it
    gives is not ours

- claim: "hw_train: MADQN trains in a third"
  reason: >-
    readings items 2 and 10 (8-output single agent; minutes as control steps): holding one
    axis still, the single agent needs 1.49x MADQN's steps over 100 episodes, not 3x (the
    measured compute, this host's wall clock, is the sensitivity row); the paper's 150 and 50 min are robot wall clock with its
    camera, link and learning between steps, which the twin does not have

- claim: "sim_train: MADQN needs fewer steps"
  reason: >-
    reading item 2 (8-output single agent): holding one axis still, the single agent ends
    its episodes sooner (7387 against 10057 steps over 100 episodes)

- claim: "hw_train: MADQN converges"
  reason: >-
    reading item 2 (8-output single agent) and the twin's assumptions (map): on the twin
    the single agent converges too (its final 10-episode rolling error 0.24 mm against
    the 0.35 mm band, MADQN 0.23 mm; the per-seed margin lies below 0, contradicted),
    though it needs more steps (the fewer-steps claim holds: 7601 against 5098)

- claim: "payload point tracking improves with online steps"
  reason: >-
    the twin's payload (models.md; the same mechanism as KMOC's payload rows): the policy
    trained without payload reaches the point within the arrival band from the first
    episodes at 0, 10 and 30 g (seed-mean episode error 0.22-0.26 mm in episodes 1-5,
    0.19-0.23 mm in 16-20): 30 g moves the twin's tip by less than one 0.2 mm action, so
    online learning has little error to remove and the first-5 minus last-5 difference
    (0.010 to 0.019 mm) does not leave the seeds' spread (inconclusive)

- claim: "MADQN beats KMOC: payload"
  reason: >-
    reading of KMOC (item 14): the 3-D step tracks the 30 g circle and square at
    0.23-0.24 mm, MADQN's discrete 0.1-0.2 mm steps leave 0.27-0.28 mm; the paired
    interval lies below 0 on the circle (contradicted) and straddles it on the square
    (inconclusive). Against the open-loop reading MADQN wins (2.2 mm)

- claim: "shielded MADQN beats kmoc: foam line y10"
  reason: >-
    reading of KMOC (item 14): on the y = 10 mm line KMOC's continuous steps follow the
    foam at 0.21 mm, shielded MADQN at 0.27 mm; on y = 12 mm, where the foam presses
    harder, MADQN wins (0.26 against 0.38 mm); against the open-loop reading MADQN wins
    both (1.0-1.6 mm)

- experiment: sim_train
  condition: madqn
  metric: stable_episode
  reason: >-
    reading item 13 (stabilisation of the summed return's 10-episode trailing mean
    within 10 % of its range of its final level): on the CC simulator MADQN's return
    settles by episode 24 (seeds 21-27), the paper's by 60-70; its simulator
    is not described beyond the CC model, so the learning speed it gives is not ours

- experiment: hw_train
  condition: "*"
  metric: control_time_min
  reason: >-
    reading item 10: ours are the training's control steps at the paper's 20 Hz (4.2 and
    6.3 min), the paper's 50 and 150 min are robot wall clock with its camera, TCP link
    and learning between steps, which the twin does not have

- experiment: hw_train
  condition: dqn/madqn
  metric: train_time_ratio
  reason: >-
    reading item 2 (8-output single agent, one axis a step): the single agent needs 1.49x
    MADQN's steps over 100 episodes on the twin, not 3x; the joint 16-action reading is
    a map axis

- experiment: trajectory
  condition: "*"
  metric: max
  reason: >-
    maxima grow with the samples taken, and the paths' sizes and periods are assumptions
    (the paper gives none: docs/models.md): the shielded maxima are 1.85-2.16x the paper's,
    the unshielded 0.47-2.60x, while every RMS of the same runs is within 0.88-1.19x

- claim: "foam: the (10, 16) error declines"
  reason: >-
    the foam assumptions (readings item 7, models.md): on the twin the (10, 16) episode
    error has no trend over the 20 repeats (slope +0.004 mm per repeat, interval -0.012
    to 0.020): most repeats end at 0.15-0.35 mm, with spikes to 0.6-1.7 mm at any repeat
    (the largest at the 19th of one seed), not a start-up error that learning removes

- claim: "tracking recovers after rod contact"
  reason: >-
    reading item 6 (the rod presses with 2 N): on the twin the push barely moves the
    tracking error (2.5 s means 0.20-0.24 mm during both contacts against 0.23-0.25 mm
    before, with single spikes to 0.7 mm), so there is little to recover from: the RMS in
    the 20 s after each contact (0.25-0.26 mm) is no lower than that during it
    (0.25 mm): after the first contact slightly higher (contradicted), after the second
    within the seeds' spread (inconclusive)

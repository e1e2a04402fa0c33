# What honestly does not reproduce on the twin, and why (measured; see README, Results).
# Number entries: {experiment, condition, metric, reason}; fields are shell-style patterns.
# Claim entries: {claim: <start of the claim's text>, reason}.
# The tables show these reasons; tests/test_paper.py skips the listed items with them.

- experiment: hw_train
  condition: madqn
  metric: rms_after_*
  reason: >-
    slower start on the twin: epsilon is still 0.08 after 25 episodes of 200 steps and the
    one-step actuation delay makes the early policy overshoot; the 25-episode windows
    also keep a few bad episodes (mean final error of episodes 91-100: 0.34 mm, paper 0.25)

- experiment: trajectory
  condition: square/no_shield
  metric: rms
  reason: &dither >-
    MADQN dithers: there is no zero action, and the smallest action (0.1 mm of cable
    unshielded; 0.025-0.05 mm shielded, 0.1-0.2 mm of tip) under one step of actuation
    delay and 0.1 mm tracker noise leaves 0.4-0.6 mm RMS shielded; across experiments the
    paper's errors are 1.3-2.8x smaller, these rows by just over 2x
- {experiment: payload, condition: "point/0g", metric: rms, reason: *dither}
- {experiment: payload, condition: "point/10g", metric: rms, reason: *dither}
- {experiment: foam, condition: "point/0,8/shield", metric: rms, reason: *dither}
- {experiment: foam, condition: "line/*/madqn_shield", metric: rms, reason: *dither}

- experiment: payload
  condition: "*/kmoc"
  metric: rms
  reason: >-
    KMOC here is closed loop on the measured tip: a payload bends the Jacobian but not
    the fixed point, so it settles at the tracker noise floor (0.2 mm) instead of the
    paper's 0.53-0.68 mm

- experiment: nitinol
  condition: "*/madqn"
  metric: rms
  reason: >-
    MADQN does not control the twin of the nitinol tube: one mm of cable moves its tip
    about 15 mm, so even the 0.05 mm shield floor is a 0.75 mm step, and its superelastic
    branches and 10 g payload keep the tip 4 mm off; training afresh on it
    (nitinol.init=scratch) measured no better (4.4 and 4.9 mm)

- claim: "sim_train: MADQN converges"
  reason: >-
    in the CC simulator without the shield the smallest action (0.1 mm) moves the tip
    about 0.46 mm and there is no zero action, so no episode can hold 0.25 mm for 10
    steps and both learners dither at 0.3-0.6 mm; the single-agent DQN is not behind

- claim: "sim_train: MADQN needs fewer steps"
  reason: >-
    no episode ends early in the unshielded CC simulator (see above): both need all
    20000 steps of 100 episodes

- claim: "every shielded RMS < 1 mm"
  reason: >-
    the foam target (10, 16) needs about 88 degrees of bend and the foam pushes back, so
    the twin stops at its 90-degree cable limit 4-6 mm short; the rod contact and the
    nitinol tube (below) also exceed 1 mm

- claim: "payload point RMS < 0.35 mm"
  reason: >-
    the shielded MADQN's dithering (0.4-0.5 mm RMS of the final error, see the rms rows)
    exceeds the 0.35 mm success band at every payload

- claim: "MADQN beats KMOC: payload"
  reason: KMOC settles at the tracker noise floor on the twin (see the payload kmoc rows)

- claim: "shielded MADQN beats kmoc: foam"
  reason: >-
    KMOC's continuous steps follow the foam lines at 0.27-0.5 mm; MADQN's discrete ones
    dither at 0.6-0.7 mm

- claim: "MADQN beats KMOC: nitinol"
  reason: MADQN does not control the twin of the nitinol tube (see the nitinol rows)

- claim: "error during rod contact"
  reason: >-
    the twin is soft at mid length (0.28 N/mm at disk 8): pressing with 2 N displaces the
    middle by about 7 mm, which the 2-DoF robot cannot keep off its tip; the paper's
    robot stayed within 0.62 mm

# The bench of Fig. 4: the robot, the foam under it and the rod at mid length.
# Empty values keep the twin's documented defaults (docs/models.md).
gravity: null   # null: the twin's default direction (+y, the robot lies horizontal)
foam: {}        # madqn.robot.scene.Foam fields, e.g. {amplitude_mm: 4.0}
rod:            # TwinPlant rod keywords (the collision stage sets force and windows)
  rod_ramp_s: 10.0   # assumption: the linear actuator advances and recedes over 10 s

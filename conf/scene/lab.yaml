# The bench of Fig. 4: the robot, the foam under it and the rod at mid length.
# Geometry values default to the twin's documented ones (docs/models.md).
gravity: null   # null: the twin's default direction (docs/models.md)
foam: {}
rod: {}

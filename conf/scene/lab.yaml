# The bench of Fig. 4: robot hanging along gravity, foam under it, rod at mid length.
# Geometry values default to the twin's documented ones (docs/models.md).
gravity: [0.0, 0.0, 1.0]
foam: {}
rod: {}

# @package _global_
# The paper's experiment sizes (the defaults in config.yaml).

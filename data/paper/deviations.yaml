# Reproduced numbers that honestly do not reproduce: a list of
# {experiment, condition, metric, reason}; a missing or "*" field matches any value.
[]

# Kinematics-model-based optimal control on the CC Jacobian (does not learn).
kind: kmoc
kmoc_gain: null     # null: the library default (docs/controllers.md)
kmoc_lambda: null

# The dynamic twin (madqn.robot.mujoco_plant): the twin's robot in MuJoCo, with inertia,
# damping, cable friction and the payload hung on a string; its own parameters under
# `dynamic` (madqn.robot.mujoco_model.DynamicParams, docs/models.md "The dynamic twin"),
# e.g. plant=mujoco plant.dynamic.string_mm=40. The nitinol tube stays quasi-static.
kind: mujoco
dynamic: {}

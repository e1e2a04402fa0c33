# The embedded hardware twin (madqn.robot.twin), in-process.
kind: twin

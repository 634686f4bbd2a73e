# Unitree G1 from example-robot-data (29 hinges, 33.3 kg): the package's URDF for Pinocchio and, with the
# project's actuators, sensors, floor and home pose, for MuJoCo (hoapexp.robot.erd, robots/g1/README.md).
_target_: hoapexp.robot.registry.get_robot
name: g1

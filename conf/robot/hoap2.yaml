# Fujitsu HOAP-2 (robots/hoap2): 25 hinge joints and a free base; one file for MuJoCo and Pinocchio.
_target_: hoapexp.robot.registry.get_robot
name: hoap2

# Gyro feedback on the servo targets, dq = gain * gyro axis, both legs: ankle roll from the roll rate, hip
# pitch from the pitch rate, hip yaw from the yaw rate (rad per rad/s, positive: stabilising in the
# robot's joint convention; hoapexp.regen.control.stabiliser), and the hip yaws from the heading error (rad
# per rad: half the error turned back in a stance phase), fixed for every walk and speed
_target_: hoapexp.regen.control.stabiliser.GyroFeedback
gains:
  lleg_joint_6: {axis: roll, gain: 0.07}
  rleg_joint_6: {axis: roll, gain: 0.07}
  lleg_joint_3: {axis: pitch, gain: 0.05}
  rleg_joint_3: {axis: pitch, gain: 0.05}
  lleg_joint_1: {axis: yaw, gain: 0.04}
  rleg_joint_1: {axis: yaw, gain: 0.04}
heading:
  lleg_joint_1: 0.5
  rleg_joint_1: 0.5

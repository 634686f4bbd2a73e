# Gyro feedback on the servo targets, dq = gain * gyro axis, both legs (keys: leg roles, each the joint of
# both legs; or joint names): ankle roll from the roll rate, hip pitch from the pitch rate, hip yaw from the
# yaw rate (rad per rad/s, positive: stabilising in the robot's joint convention;
# hoapexp.regen.control.stabiliser), and the hip yaws from the heading error (rad per rad: half the error
# turned back in a stance phase), fixed for every walk and speed
_target_: hoapexp.regen.control.stabiliser.GyroFeedback
gains:
  ankle_roll: {axis: roll, gain: 0.07}
  hip_pitch: {axis: pitch, gain: 0.05}
  hip_yaw: {axis: yaw, gain: 0.04}
heading:
  hip_yaw: 0.5

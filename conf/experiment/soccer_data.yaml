# @package _global_
# Simulate the soccer session (the papers' seven behaviours) on the HOAP-2 model, save recording.npz and draw
# it. Add video=true for an MP4 of the robot (software rendering: a few minutes).
#   python -m hoapexp +experiment=soccer_data hydra.run.dir=DIR
defaults:
  - override /data: soccer

task: data
hydra:
  job:
    name: soccer_data

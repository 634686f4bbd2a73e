# @package _global_
# Segment a robot recording of your own (.npz, .csv, .npy) with the robot default (the session's):
#   python -m hoapexp +experiment=segment_file data.path=FILE data.rate_hz=100 [data.labels=LABELS.csv]
# Labels (a CSV of start,end,label rows, frames, end exclusive) turn on the evaluation. Human motion capture
# has a preset of its own: +experiment=segment_mocap.
defaults:
  - override /data: file
  - override /preprocess: robot
  - override /reducer: nlpca
  - override /segmenter: curves
  - override /hydra/launcher: local

task: segment
hydra:
  job:
    name: segment_file

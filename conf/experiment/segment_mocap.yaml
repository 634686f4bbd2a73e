# @package _global_
# Segment human motion capture (CMU .amc with its .asf, or a .csv / .npy of joint angles in degrees or
# radians) with one default for every recording:
#   python -m hoapexp +experiment=segment_mocap data.path=FILE data.rate_hz=120 [data.labels=LABELS.csv]
# The angles without the root, in radians, centred (preprocess: mocap), PCA to every component above the mean
# component variance (the Kaiser-Guttman rule: a component carries more than an average channel; at least 3),
# so that behaviours told apart only by a few joints keep their own dimensions; and the curve
# segmenter with the settings for people: one person's repeats of a behaviour vary far more than a robot's,
# so two stretches are one behaviour when each curve explains the other within a factor of 8; and a person
# may do an exercise for little more than one of its cycles (a twist, a squat), so a behaviour is at least one
# cycle long: the least a closed curve needs to be seen whole.
defaults:
  - override /data: file
  - override /preprocess: mocap
  - override /reducer: pca
  - override /segmenter: curves
  - override /hydra/launcher: local

task: segment
reducer:
  selection: kaiser
segmenter:
  merge_ratio: 8.0
  min_cycles: 1.0
hydra:
  job:
    name: segment_mocap

# @package _global_
# The main job: the simulated soccer session (generated, or taken from the cache) -> z-scored 20 motion
# joints -> NLPCA to 3-D -> the curve segmenter with the robot default (segments as CNLPCA curves, repeats
# merged into abstract actions) -> evaluation against the session's ground truth, beside the baseline
# segmenters (segmenter=cnlpca is paper 1's incremental Table 1 and Table 2).
#   python -m hoapexp +experiment=soccer_seg hydra.run.dir=DIR
#   python -m hoapexp +experiment=soccer_seg --multirun segmenter.merge_ratio=1.5,2,3
defaults:
  - override /data: soccer
  - override /reducer: nlpca
  - override /preprocess: robot
  - override /segmenter: curves
  - override /hydra/launcher: local

task: segment
hydra:
  job:
    name: soccer_seg

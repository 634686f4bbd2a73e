# Behaviours as curves in latent space (hoapexp/segment/curves.py): candidate cuts where the statistics of
# one cycle change, then the same-behaviour test between the CNLPCA curves of stretches joins neighbours and
# groups repeats into actions; each action is a cycle, a stroke or a still posture (BIC). The period, the
# working rate, the noise level and the candidate penalty come from the recording (metrics.json:
# segmenter.estimates). These are the values for robot recordings, which repeat a gait to within their
# noise: two stretches are one behaviour when each curve explains the other within a factor of 2
# (merge_ratio), and a behaviour lasts at least 2.5 cycles (min_cycles), longer than a robot's stop-and-start
# between behaviours. The human motion capture preset (segment_mocap) sets its own.
_target_: hoapexp.segment.curves.CurveSegmenter
samples_per_cycle: 30
merge_ratio: 2.0
transition_ratio: 8.0
min_cycles: 2.5
kinds: [cycle, stroke, still]
default_period_s: 1.0
# Three alternatives, each off by default (docs/recognition.md compares them on the labelled recordings):
# time_scales: local (candidate cuts at each window's own period), same_behaviour: mixture (the merge
# threshold from a two-component mixture on the recording's own distances), placement: passage (cuts at the
# middle of a modelled pause between two behaviours).
time_scales: global
same_behaviour: ratio
placement: crossing
hidden: 3
max_iter: 200
restarts: 3
weight_decay: 1.0e-06
backend: numpy
max_train: 400
seed: ${seed}
progress: ${progress}

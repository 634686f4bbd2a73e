# ruptures' KernelCPD change-point detection (penalised: no number of cuts needed).
_target_: hoapexp.segment.kernel_cpd.KernelCPD
kernel: rbf
pen_per_log: 2.0
pen: null
n_bkps: null
min_size_s: 1.0
jump_s: 0.05
standardize: true

# Robot recordings (paper 1 section 4): the robot's 20 motion joints when the recording has them all (else
# every channel), each z-scored to zero mean and unit variance.
_target_: hoapexp.reduce.preprocess.Preprocessor
channels: null
exclude: []
joints: null
scale: zscore
features: angles
unwrap: false
drop_constant: true

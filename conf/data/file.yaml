# A user's recording: .npz, .csv, .npy or CMU .amc (+ .asf); labels from a start,end,label CSV.
_target_: hoapexp.data.files.FileSource
path: ???
rate_hz: null
labels: null
channels: null
robot: null
asf: null
on_constant: warn
# NaN samples (dropped frames): interpolate (linear in time, with a warning) | error
missing: interpolate
# the angles' unit: auto (degrees when a value exceeds 2 pi) | rad | deg
angle_unit: auto
# the annotators' transition windows: a CSV of trial,segment,label,window_start,cut,window_end
windows: null

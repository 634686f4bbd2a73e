"""An action of a segmentation as a replay: its curve (re-timed), the decoder into servo commands, the
robot."""

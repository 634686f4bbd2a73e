# @package _global_
# The walking action of the session in another order
data: {behaviours: [turn_left, walk, kick, side_step_left, turn_right, side_step_right, walk]}

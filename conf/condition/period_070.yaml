# @package _global_
# The walking action of a session stepping every 0.7 s
data: {step_period: 0.7}

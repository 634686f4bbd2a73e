# @package _global_
# The side-step action of the default session (the action matched to side_step_right)
regen: {action: side_step_right}

# @package _global_
# The default walk, learning seed 4 (the exploration and the fits of F; the walk itself is seed 0)
regen: {seed: 4}

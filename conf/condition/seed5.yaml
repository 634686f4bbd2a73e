# @package _global_
# The default walk, learning seed 5: the exploration and the fits of F (the walk follows the
# run's seed, 0 by default)
regen: {seed: 5}

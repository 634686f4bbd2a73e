# @package _global_
# The default walk, learning seed 2 (the re-timed curve's fit fixed: the same replay for every seed)
seed: 2
regen: {retime: {seed: 0}}

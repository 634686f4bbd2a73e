# @package _global_
# The default walk, learning seed 1 (the re-timed curve's fit fixed: the same replay for every seed)
seed: 1
regen: {retime: {seed: 0}}

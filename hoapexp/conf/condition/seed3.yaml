# @package _global_
# The default walk, learning seed 3 (the re-timed curve's fit fixed: the same replay for every seed)
seed: 3
regen: {retime: {seed: 0}}

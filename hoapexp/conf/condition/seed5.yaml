# @package _global_
# The default walk, learning seed 5 (the re-timed curve's fit fixed: the same replay for every seed)
seed: 5
regen: {retime: {seed: 0}}

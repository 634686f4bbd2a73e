# @package _global_
# The default walk, learning seed 7 (the re-timed curve's fit fixed: the same replay for every seed)
seed: 7
regen: {retime: {seed: 0}}

# @package _global_
# The default walk, learning seed 4 (the re-timed curve's fit fixed: the same replay for every seed)
seed: 4
regen: {retime: {seed: 0}}

# @package _global_
# The default walk, learning seed 6 (the re-timed curve's fit fixed: the same replay for every seed)
seed: 6
regen: {retime: {seed: 0}}

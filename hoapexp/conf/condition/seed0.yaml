# @package _global_
# The default walk, learning seed 0 (the re-timed curve's fit fixed: the same replay for every seed)
seed: 0
regen: {retime: {seed: 0}}

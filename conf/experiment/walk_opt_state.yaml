# @package _global_
# walk_opt under the name it had until issue 5's 15th session (the commands in the earlier notes)
defaults:
  - walk_opt
  - _self_
hydra:
  job:
    name: walk_opt_state

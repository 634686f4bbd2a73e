# @package _global_
# walk_opt under the conditions it was not tuned on, one job per condition (conf/condition: learning seeds
# 0-7 on the default walk, step periods 0.5 and 0.7 s, the session reordered, the side-step action), one
# preset for all of them; two jobs side by side:
#   python -m hoapexp +experiment=walk_conditions --multirun +condition=glob(*)
#   python benchmarks/bench_walk_opt.py --conditions outputs/multirun/<date_time>
defaults:
  - walk_opt
  - _self_

regen:
  frames: false
hydra:
  job:
    name: walk_conditions

# hoapexp: the composed experiment. One group per component; `task` says what a run does.
#   python -m hoapexp                         -> task=info: load the robot, stand it on `home`, report
#   python -m hoapexp +experiment=soccer_data -> simulate and record the soccer session
#   python -m hoapexp +experiment=soccer_seg  -> the main job: segment the session into abstract actions
#   python -m hoapexp +experiment=walk_opt    -> regenerate the walk and optimise it
defaults:
  - robot: hoap2
  - data: soccer
  - preprocess: robot
  - reducer: nlpca
  - segmenter: cnlpca
  # the peer segmenters, each a segmenter option composed at peers.<name> (peers.kernel_cpd.pen=40; another
  # peer: +segmenter@peers.NAME=OPTION)
  - segmenter@peers.barbic_pca: barbic_pca
  - segmenter@peers.barbic_ppca: barbic_ppca
  - segmenter@peers.barbic_gmm: barbic_gmm
  - segmenter@peers.kernel_cpd: kernel_cpd
  - sensorimotor: rbf
  # the walk study's optimisers, each an optimiser option composed at optimisers.<kind>
  # (optimisers.phase.eps_theta=0.05); regen.optimisers names those that run
  - optimiser@optimisers.phase: phase
  - optimiser@optimisers.latent3d: latent3d
  - stabiliser: none
  - regen_schema
  - cost: paper
  - _self_

# info | data | segment | regen
task: info
seed: 0
# progress bars on long work
progress: true
# CPU threads of torch and of numpy's BLAS: the networks here are tiny, so one thread a job leaves the cores
# to the jobs of a --multirun instead of making their thread pools contend for them
threads: 1
# draw figures (png) into the run folder
figures: true
# with task=data: also render an MP4 of the robot (offscreen MuJoCo)
video: false

# segmentation task: the peers (keys of peers) that run beside the main segmenter on the same latent data;
# [] runs none
baselines: [barbic_pca, barbic_ppca, barbic_gmm, kernel_cpd]
# cut tolerance of the evaluation, seconds
tolerance_s: 0.5
# the cache of the expensive stages (the session, the reduction, the segmentation), shared by runs and sweep
# jobs: null: $HOAPEXP_CACHE or ~/.cache/hoapexp; a shared folder on a cluster; "" turns it off.
# python -m hoapexp cache list | cache clear
cache_dir: null
# what a run returns to a sweeper (hydra/sweeper=optuna): a number of its metrics.json as a dotted path,
# e.g. after_merge.f1_window or optimisers.phase.score; null: nothing
objective: null

hydra:
  job:
    name: hoapexp
    chdir: false
  help:
    app_name: hoapexp
    template: |-
      hoapexp: motion recognition and regeneration on the HOAP-2 humanoid (MuJoCo, Pinocchio, torch, CasADi).
      A long recording is reduced to a 3-D latent curve, segmented into abstract actions with no prior number of
      motions, and an action is replayed and optimised against its predicted gyro.

      Usage: hoapexp [+experiment=PRESET] [key=value ...] [--multirun key=a,b,...]
             (python -m hoapexp is the same)

      Presets (a preset is added to the config, hence the +):
        +experiment=soccer_seg     the main job: simulate the soccer session, segment it, evaluate
        +experiment=soccer_data    simulate and record the session (recording.npz, figures; video=true: MP4)
        +experiment=segment_file   segment a robot recording: data.path=FILE data.rate_hz=HZ [data.labels=CSV]
        +experiment=segment_mocap  segment human motion capture: data.path=FILE data.rate_hz=120 [data.labels=CSV]
        +experiment=walk_opt       regenerate the walk, learn F, optimise theta (1-D) and z (3-D), faster gaits
        +experiment=walk_opt_paper the same study in the papers' setup (gyro-only F, one-step objective)
        +experiment=walk_conditions walk_opt under the conditions of conf/condition (--multirun +condition=glob(*))
        +experiment=tune_segment   Optuna: tune the segmenter on a labelled recording (with --multirun)
        +experiment=tune_walk      Optuna: tune the phase optimiser's weights on the walk (with --multirun)

      Tasks (task=..., set by the presets): info (load the robot, the default), data, segment, regen.

      Config groups (choose with group=option; keys with group.key=value; each option a file of conf/GROUP/):
      ${hoapexp.groups:}

      Peers of the segmentation: baselines=[...] names them, each a segmenter option composed at peers.NAME
        (peers.kernel_cpd.pen=40; +segmenter@peers.cnlpca=cnlpca baselines=[cnlpca] adds paper 1's).

      The walk study's optimisers: regen.optimisers=[...] names those that run, each an optimiser option composed at
        optimisers.NAME (optimisers.phase.eps_theta=0.05, optimisers.latent3d.tube_radius=0.02).

      Examples:
        hoapexp +experiment=soccer_seg hydra.run.dir=out/seg
        hoapexp +experiment=segment_mocap data.path=86_02.amc data.rate_hz=120
        hoapexp +experiment=soccer_seg --multirun segmenter.merge_ratio=1.5,2,3
        hoapexp +experiment=soccer_seg --cfg job     (print the composed config)

      Sweeps: --multirun with hydra/launcher=local (joblib, 2 jobs; the presets'), ray (local, or hydra.launcher.ray.init.address=...)
      or slurm (submitit); ray, slurm and the tune_* presets need pip install "hoapexp[cluster]". A failed job writes
      error.txt and the others go on.

      Results land in outputs/<job>/<date_time>/ (segments.csv, metrics.json, figures).
      Hydra's own options: hoapexp --hydra-help
  run:
    dir: outputs/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    # job number only: an override holding a path (data.path=..., regen.segmentation_run=...) would nest
    # folders; each job's own overrides are in its .hydra/overrides.yaml
    subdir: ${hydra.job.num}

# regeneration task (task=regen, +experiment=walk_opt): the regen block is the typed schema
# hoapexp.regen.study.settings.Regen (every key, its default and what it means); the cost group sets
# regen.cost, each optimiser's objective as named terms (conf/cost). python -m hoapexp --cfg job shows it all.

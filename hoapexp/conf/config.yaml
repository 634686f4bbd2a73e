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
  - sensorimotor: rbf
  - optimiser: phase
  - _self_

# info | data | segment | regen
task: info
seed: 0
# progress bars on long work
progress: true
# CPU threads of torch and of numpy's BLAS: the networks here are tiny, and extra threads only fight
# (two jobs of a --multirun on 2 cores ran 10-40x slower with the default thread pools)
threads: 1
# draw figures (png) into the run folder
figures: true
# with task=data: also render an MP4 of the robot (offscreen MuJoCo)
video: false

# segmentation task: the segmenters run beside the main one on the same latent data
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
        +experiment=tune_segment   Optuna: tune the segmenter on a labelled recording (with --multirun)
        +experiment=tune_walk      Optuna: tune the phase optimiser's weights on the walk (with --multirun)

      Tasks (task=..., set by the presets): info (load the robot, the default), data, segment, regen.

      Config groups (choose with group=option; keys with group.key=value):
        robot         hoap2
        data          soccer (the simulated session), file (npz, csv, npy, CMU amc)
        preprocess    robot (20 motion joints, z-scored), mocap (angles less the root, radians)
        reducer       nlpca (20-25-3-25-20 torch net), pca
        segmenter     curves, cnlpca (paper 1, Tables 1-2), barbic_pca, barbic_ppca, barbic_gmm, kernel_cpd
        sensorimotor  rbf (time-delay RBF model F as a casadi.Function)
        optimiser     phase (theta per step), latent3d (a 3-D latent point per step)

      Examples:
        hoapexp +experiment=soccer_seg hydra.run.dir=out/seg
        hoapexp +experiment=segment_mocap data.path=86_02.amc data.rate_hz=120
        hoapexp +experiment=soccer_seg --multirun segmenter.merge_ratio=1.5,2,3
        hoapexp +experiment=soccer_seg --cfg job     (print the composed config)

      Sweeps: --multirun with hydra/launcher=local (joblib, 2 jobs; the presets'), ray (local, or hydra.launcher.ray.init.address=...)
      or slurm (submitit); a failed job writes error.txt and the others go on.

      Results land in outputs/<job>/<date_time>/ (segments.csv, metrics.json, figures).
      Hydra's own options: hoapexp --hydra-help
  run:
    dir: outputs/${hydra.job.name}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${now:%Y-%m-%d_%H-%M-%S}
    # job number only: an override holding a path (data.path=..., regen.segmentation_run=...) would nest
    # folders; each job's own overrides are in its .hydra/overrides.yaml
    subdir: ${hydra.job.num}

# regeneration task (task=regen, +experiment=walk_opt): replay an action, learn F, optimise
regen:
  # null: run the segmentation (data/reducer/segmenter above) inline into <run>/segmentation; or a folder
  # with models.npz and latent.npz of a finished segmentation run
  segmentation_run: null
  # null: the action matched to "walk" (else the one with the most frames); or an action id
  action: null
  # seconds of walking per run (after a blend_s blend from home); exploration runs: explore_duration_s
  duration_s: 20.0
  explore_duration_s: null
  blend_s: 1.0
  control_dt: 0.01
  iterations: 3
  # iteration 0: replays with random phase steps in (floor, floor + eps_theta]
  exploration_runs: 2
  # and, for the latent optimiser's F only, replays that also move the latent point at random inside its
  # tube around the curve (0: F(z) sees only on-curve postures before its first iteration)
  latent_explore_runs: 0
  # each random step held for this many control steps (1: a new one every step)
  explore_hold_steps: 1
  # the same for the latent optimiser's F (null: explore_hold_steps); another value gives that F exploration
  # runs of its own (explore_l0, ...; and at each faster gait), the phase optimiser's F keeping explore0, ...
  latent_explore_hold_steps: null
  # lower end of the phase interval, as a fraction of the action's own phase step (0: the papers' interval)
  phase_floor: 0.8
  optimisers: [phase, latent3d]
  # eps_theta of latent3d when it is not the selected optimiser group (null: optimiser.eps_theta)
  latent_eps_theta: null
  # eps_theta of iteration 0's random replays (null: the largest eps_theta of the optimisers run, so a run
  # of one optimiser explores as a run of both does only when their eps agree)
  explore_eps_theta: null
  # faster gaits: the cycle period divided by each factor (eps_theta and the floor scale with it)
  speedups: [1.5, 2, 3]
  # the interval's lower end at the faster gaits, as a fraction of the faster phase step (null: phase_floor).
  # Its upper end stays (phase_floor + eps_theta / step) x the faster step. A low floor lets the optimiser
  # slow a gait that is too fast to walk (paper 2: "skip" or hold actions); 0 is the papers' interval
  speedup_floor: null
  speedup_duration_s: null
  # learning iterations at each faster gait (after one exploration run at that speed)
  speedup_iterations: 1
  # settings of the phase optimiser at the faster gaits only, e.g. {horizon: 30, rollout_rate: held}: a
  # long horizon that keeps each candidate's rate shows where a rate leads (conf/optimiser/phase.yaml).
  # On the command line: +regen.speedup_phase.horizon=30, or ++regen.speedup_phase={horizon:30,...}
  speedup_phase: {}
  # the same for the latent optimiser at the faster gaits (keys of conf/optimiser/latent3d.yaml over regen.latent)
  speedup_latent: {}
  # compare the optimiser with its dense grid every this many steps (0: never)
  check_every: 20
  # frames of the walks side by side (offscreen MuJoCo in software: slow)
  frames: false
  n_frames: 4
  # decode latent points into the servo commands that produced the measured postures (ridge fit on the
  # action's frames of the recording, when it has q_cmd), not into the measured angles, which lag them
  command_decoder: true
  # settings of latent3d when it is not the selected optimiser group, e.g. {tube_radius: 0.05}
  latent: {}
  # phase optimiser only: Gamma + rate_cost * (step / nominal step - 1)^2, a pull towards the action's own
  # phase rate (0: the papers' objective); see hoapexp/regen/rate_cost.py
  rate_cost: 0.0
  # phase optimiser only: Gamma + rate_change_cost * ((step_t - step_{t-1}) / nominal step)^2, a cost on
  # changing the phase step from one control step to the next (0: none); see hoapexp/regen/rate_cost.py
  rate_change_cost: 0.0
  # phase optimiser only: Gamma + lag_cost * (lag / (lag_steps x nominal step))^2, lag = the plain replay's
  # phase minus theta_t: the optimiser may slow where the predicted gyro is high if it catches up where it
  # is low, so the walk keeps its distance (0: the papers' objective); see hoapexp/regen/rate_cost.py
  lag_cost: 0.0
  lag_steps: 10.0
  # integral action on that pull: the reference runs ahead by the summed lag so far / lag_integral_steps
  # (at most lag_steps nominal steps), so that a steady lag is worked off (0: none)
  lag_integral_steps: 0.0
  # the same pull for latent3d, on the phase of its curve point (0: none; the same lag_steps)
  latent_lag_cost: 0.0
  # the lag cost at the faster gaits (null: lag_cost); 0 lets a gait too fast to walk slow down for good
  speedup_lag_cost: null
  # replay the action's curve re-timed (phase uniform in time) and refitted on its steady cycles, at their
  # phase rate; enabled false: the CNLPCA curve as segmented, at the mean rate of its whole segments
  retime:
    enabled: true
    margin_s: 1.5
    hidden: 12
    period_tol: 0.1
    # L-BFGS iterations refining the command decoder on the re-timed curve (0: its output layer only)
    decoder_iters: 300
    # seed of the re-timed curve's fit (null: the run's seed). The replay, the baseline walk, depends on
    # it: fix it to compare learning seeds (seed=...) on one baseline
    seed: null

"""Motion regeneration, one folder per concept: ``model`` (F and the sensory state it predicts), ``objective``
(the cost terms), ``optimise`` (the phase and the latent optimiser on one core), ``replay`` (an action's
curve on the robot), ``control`` (the policies and their runs in MuJoCo), ``study`` (the walk study's
settings, plan and stages)."""

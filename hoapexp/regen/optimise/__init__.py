"""The per-step optimisers: one grid + NLP + fallback core (:mod:`~hoapexp.regen.optimise.core`), the phase
optimiser (theta_t on an interval) and the 3-D latent optimiser (z_t in a tube around the action's curve)."""

"""The sensorimotor model F (time-delay RBF networks as CasADi functions), the sensory state it predicts, and
the NLPCA networks of the segmentation as CasADi expressions."""

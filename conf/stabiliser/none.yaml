# No feedback stabiliser: the walks as planned (the study runs no stabilised peer)
_target_: hoapexp.regen.control.stabiliser.NoFeedback

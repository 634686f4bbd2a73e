# Human motion capture as people prepare it: the joint angles without the root's six channels (where the
# subject stands and faces is not the posture), in radians, centred but not rescaled, wraps at +-180 degrees
# undone. joints: [lowerback, upperback, thorax, lowerneck, upperneck, head, rhumerus, rradius, lhumerus,
# lradius, rfemur, rtibia, lfemur, ltibia] keeps the 14 joints of the ACA/HACA protocol; features: sincos
# or quat_log (each bone's rotation as a rotation vector) are the protocol's angle features.
_target_: hoapexp.reduce.preprocess.Preprocessor
channels: null
exclude: ["root_*"]
joints: null
scale: none
features: angles
unwrap: true
drop_constant: true

# The simulated soccer session: the papers' seven behaviours, gait generator -> MuJoCo, cached by config and
# code (in the run's cache_dir).
_target_: hoapexp.data.soccer.SoccerSession
# the robot of the robot group (hoap2 or g1: the pattern generator reads its legs from the model)
robot: ${robot.name}
behaviours: [walk, turn_right, turn_left, walk, side_step_right, side_step_left, kick]
steps_per_behaviour: 16
rate_hz: 100.0
noise_std: 0.0
seed: ${seed}
cache_dir: ${cache_dir}
progress: ${progress}
step_length: 0.03
lateral_step: 0.025
yaw_per_step: 0.2
step_period: 0.6
double_support_ratio: 0.3
lift: 0.025
knee_bend: 1.0
arm_swing: 0.3
kick_foot: right
kick_reach: 0.08
allow_fall: false
# close the loop with the balance feedback (capture-point foot placement, ankle damping; hoapexp.gait.balance)
balance: false
# correct the plan by its whole-body dynamics (Pinocchio: its multibody ZMP, the servos' deflection under its
# torques; hoapexp.gait.dynamics); null: the robot's default (hoapexp.robot.registry, RobotSpec.whole_body)
whole_body: null

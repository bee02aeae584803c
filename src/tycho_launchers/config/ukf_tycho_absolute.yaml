# robot_localization ukf_localization_node parameters of every tag's filter: the default of
# multi_camera.launch fusion:=robot_localization (ukf_config:=.../ukf_tycho.yaml gives the original's).
# Every key is the original's (ukf_tycho.yaml) except the ones marked CHANGED, each with what it
# prevents; robot_localization's behaviour behind each reason: docs/fusion.md.
# The transformers also publish each camera's own measurement covariance (from its resolution) instead
# of the original's fixed 1e-6, and publish a tag only once the camera has confirmed its ID (a new or
# jumping ID: seen in 2 of 3 frames near one place): robot_localization starts a filter at the first
# message of a topic and never drops it, so a misread must never reach it.
frequency: 30
two_d_mode: true
transform_time_offset: 0.0
transform_timeout: 0.0
print_diagnostics: true
permit_corrected_publication: false
debug: false
debug_out_file: robot_localization_debug.txt
publish_tf: true
publish_acceleration: false
# CHANGED (default 1/frequency): a tick with no message queued predicts the filter to "now" once
# sensor_timeout has passed since its last measurement. Camera images arrive 50–400 ms after they are
# taken, always more than 1/30 s: with the default, every empty tick jumps the filter to now, each late
# image is then fused as if taken now (the pose trails the truth by the latency) and nothing is
# published on that tick (14.5–18 Hz instead of 30). 0.25 s is above the cameras' frame period plus
# latency: between images the filter waits for them; a tag unseen for 0.25 s is predicted as before.
sensor_timeout: 0.25

map_frame: map
odom_frame: odom
base_link_frame: base_link
world_frame: odom

# CHANGED: all three cameras absolute (the original fused cameras 0 and 1 differentially). With
# differential inputs, losing camera 2 leaves the pose dead-reckoned from differences whose covariance
# robot_localization scales by dt: the yaw variance grows without a reference until the UKF's circular
# mean flips it by π and the filter turns NaN (the yaw flip) — robots were thrown 0.94 m across the
# arena in 30 s. Absolute poses from every camera keep x, y and yaw observed whichever camera sees the
# tag, and a tag seen by cameras 0 or 1 alone starts at its real place (a differential start is at the
# origin).
# CHANGED: odomN_pose_rejection_threshold 5 (default: none, DBL_MAX). The Mahalanobis distance of a pose
# to the prediction, with robot_localization's own covariance (about Q·Δt, 3.3 cm and 2° at 45 images a
# second: its covariance after a correction), must be below 5: a pose more than about 16 cm off is rejected (a misread that got
# through, a robot's ID read on another robot), while the largest real difference — a late image fused
# unpredicted, 0.4 s × 0.13 m/s = 5 cm — passes. A robot that really was moved is accepted again within
# about a second, as the covariance grows with every rejected pose.
# CHANGED: odomN_queue_size 5 (default 1): on a busy machine the subscriber queue of one message drops
# images before the filter reads them.
# Order of the _config vectors: x y z roll pitch yaw vx vy vz vroll vpitch vyaw ax ay az.
odom0: camera_0/odom
odom0_config: [true, true, false, false, false, true, false, false, false, false, false, false, false, false, false]
odom0_differential: false
odom0_pose_rejection_threshold: 5.0
odom0_queue_size: 5

odom1: camera_1/odom
odom1_config: [true, true, false, false, false, true, false, false, false, false, false, false, false, false, false]
odom1_differential: false
odom1_pose_rejection_threshold: 5.0
odom1_queue_size: 5

odom2: camera_2/odom
odom2_config: [true, true, false, false, false, true, false, false, false, false, false, false, false, false, false]
odom2_differential: false
odom2_pose_rejection_threshold: 5.0
odom2_queue_size: 5

use_control: false
stamped_control: false
control_timeout: 0.2
control_config: [false, false, false, false, false, false]
acceleration_limits: [1.3, 0.0, 0.0, 0.0, 0.0, 3.4]
deceleration_limits: [1.3, 0.0, 0.0, 0.0, 0.0, 4.5]
acceleration_gains: [0.8, 0.0, 0.0, 0.0, 0.0, 0.9]
deceleration_gains: [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]

process_noise_covariance: [
  0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.05, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.06, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.03, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.03, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.06, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.025, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.025, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.04, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.02, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.01, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.015
]

initial_estimate_covariance: [
  1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9, 0.0,
  0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0e-9
]

alpha: 0.001
kappa: 0
beta: 2

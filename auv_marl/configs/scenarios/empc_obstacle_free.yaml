# EMPC ([EMPC]), scenario A: three kinematic AUVs, leader AUV0 + followers AUV1-2 in an
# equilateral triangle of side 4 m behind the leader, no obstacles.
name: empc_obstacle_free
paper: "EMPC ([EMPC]) scenario A, Wang et al., JMSE"
description: >
  Leader AUV0 steered onto x = y = z = t, heading pi/4 (target (20, 20, 20) at t = 20 s);
  followers keep length l = 4 m and azimuths +-30 deg (eq. 3). Sampling Tp = 0.1 s,
  speed bound a = 2 m/s per axis, yaw-rate bound 1 rad/s.
dt: 0.1
max_steps: 250
seed: 0
leader:
  kind: vehicle
  reference: {type: empc}
  # eta0 is partly garbled in the source ("[-2, -5, 2, 0]" reconstructed, [EMPC])
  initial_pose: [-2.0, -5.0, 2.0, 0.0]
  gain: 1.0
  max_speed: 2.0
  max_yaw_rate: 1.0
team:
  - model: kinematic_auv
    count: 2
    params: {max_linear_speed: 2.0, max_yaw_rate: 1.0}
    initial_states:
      - [-3.0, 4.0, 1.0, 0.0]
      - [2.0, 3.0, 0.0, 0.0]
    disturbance: {type: empc, c0: 0.05}
formation: {type: empc}
comm:
  channels:
    - name: state
      graph: {type: complete, pinned: all}
sensing: {range: 20.0, k_obstacles: 3}
collision_radius: 1.0
vehicle_radius: 0.5
baseline:
  target: [20.0, 20.0, 20.0]
  safe_distance: 1.0
terminate_on_collision: false

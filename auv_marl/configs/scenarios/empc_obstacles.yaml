# EMPC ([EMPC]), scenario B: the same three kinematic AUVs among the obstacles of Table 2.
name: empc_obstacles
paper: "EMPC ([EMPC]) scenario B, Wang et al., JMSE"
description: >
  Initial poses eta0 = [1, 1, 5, 0], eta1 = [1, 10, -7, 0], eta2 = [1, -7, -2, 0]; obstacles:
  spheres (10,10,19) D 6 and (20,23,25) D 5, vertical cylinders (40,46,-85) D 3 h 85 and
  (40,60,-40) D 6 h 85, box (37,22,-40) 12.5 x 12.5 x 45. The paper does not give the
  leader's path for B; we use the straight line documented in docs/scenarios/empc_obstacles.md.
dt: 0.1
max_steps: 400
seed: 0
leader:
  kind: vehicle
  # Leader path changed by the EMPC baseline (docs/baselines/empc.md, "Scenario B path"): the
  # earlier line (1, 1, 5) + t (1, 1, 0.55) kept every formation slot >= 4 m from every
  # obstacle, so nothing had to be avoided. This line keeps the leader >= 1.7 m clear while
  # the followers' slots cut through both spheres (signed distance down to -0.54 m).
  reference: {type: line, start: [0.0, 0.0, 8.0], velocity: [0.8, 1.2, 0.7], heading: 0.982793723247329}
  initial_pose: [1.0, 1.0, 5.0, 0.0]
  gain: 1.0
  max_speed: 2.0
  max_yaw_rate: 1.0
team:
  - model: kinematic_auv
    count: 2
    params: {max_linear_speed: 2.0, max_yaw_rate: 1.0}
    initial_states:
      - [1.0, 10.0, -7.0, 0.0]
      - [1.0, -7.0, -2.0, 0.0]
    disturbance: {type: empc, c0: 0.05}
formation: {type: empc}
obstacles:
  - {type: empc_table2}
comm:
  channels:
    - name: state
      graph: {type: complete, pinned: all}
sensing: {range: 15.0, k_obstacles: 3}
collision_radius: 1.0
vehicle_radius: 0.0
terminate_on_collision: false
baseline:
  safe_distance: 1.0
  obstacle_horizon: 15.0

# Cooperative path following ([LYAP-OPT], LYAP-OPT "Cooperative Path Following"): three kinematic
# AUVs on parallel straight paths exchange only their path parameter gamma.
name: coop_path_following
paper: "LYAP-OPT ([LYAP-OPT]), cooperative path following with event-triggered communication"
description: >
  Paths p_i(gamma) = [gamma, y_i, z_i] (parallel lines along +x, lateral offsets y_i = 6, 0,
  -6 m, depth -5 m). The virtual leader moves along x at the common path speed v_d = 1 m/s;
  the formation offsets are the path offsets, so the env's formation error is zero exactly
  when every vehicle is on its path and gamma_i = v_d t. Vehicles start off their paths and
  out of step. Undirected line graph auv_1 - auv_2 - auv_3 (no leader link); the gamma
  exchange (baselines/path_following.py) uses this graph, its one-step delay and 10 % loss.
dt: 0.1
max_steps: 600
seed: 0
leader:
  kind: virtual
  reference: {type: line, start: [0.0, 0.0, -5.0], velocity: [1.0, 0.0, 0.0], heading: 0.0}
team:
  - model: kinematic_auv
    count: 3
    initial_states:
      - [-6.0, 8.0, -5.0, 0.0]
      - [2.0, -1.0, -4.0, 0.0]
      - [-2.0, -9.0, -6.0, 0.0]
    disturbance: {type: empc, c0: 0.05}
formation:
  type: fixed
  offsets: [[0.0, 6.0, 0.0], [0.0, 0.0, 0.0], [0.0, -6.0, 0.0]]
comm:
  channels:
    - name: state
      graph: {adjacency: [[0, 1, 0], [1, 0, 1], [0, 1, 0]], pinning: [0, 0, 0]}
      delay: {type: fixed, n_steps: 1}
      loss: {type: bernoulli, p: 0.1}
sensing: {range: 20.0, k_obstacles: 0}
collision_radius: 1.0
vehicle_radius: 0.5
terminate_on_collision: false
baseline:
  path_speed: 1.0
  path_direction: [1.0, 0.0, 0.0]

# Stress test: 16 heterogeneous followers (8 underactuated AUVs, 8 CyberShip II USVs) in a
# ring, Gauss-Markov ocean current, acoustic delays, bursty loss, range limit, obstacles.
name: stress_hetero_16
paper: "stress scenario (no paper): heterogeneous team, currents, loss and delays"
description: >
  Virtual leader on a straight surface line; 8 WL-2 AUVs and 8 CyberShip II USVs on a ring of
  radius 14 m; acoustic propagation delay (range / 1500 m/s, 0.2 s processing), Gilbert-
  Elliott bursts, 60 m range limit, copies delayed more than 20 steps dropped (never within
  60 m at 0.05 s steps: the acoustic delay stays below 6 steps); a Gauss-Markov current; two
  obstacles ahead on the path (x = 40 m and 70 m; within the default 1000 steps the leader
  reaches x = 25 m, so longer runs are needed to meet them).
dt: 0.05
max_steps: 1000
seed: 0
leader:
  kind: virtual
  reference: {type: line, start: [0.0, 0.0, 0.0], velocity: [0.5, 0.0, 0.0]}
team:
  - model: auv5
    preset: wl2
    count: 8
    uncertainty: 0.1
    initial_low: [-18.0, -18.0, -1.0, -0.05, -0.5]
    initial_high: [18.0, 18.0, 0.0, 0.05, 0.5]
    disturbance: {type: pt_adrc}
  - model: usv3
    preset: cybership2
    count: 8
    uncertainty: 0.2
    initial_low: [-18.0, -18.0, -0.5]
    initial_high: [18.0, 18.0, 0.5]
    disturbance: {type: drpsc_usv}
formation: {type: ring, radius: 14.0}
obstacles:
  - {type: sphere, center: [40.0, 20.0, -3.0], radius: 3.0}
  - {type: cylinder, center_xy: [70.0, -15.0], z_min: -30.0, z_max: 2.0, radius: 2.5}
ocean:
  current: {type: gauss_markov, mean: [0.1, 0.05, 0.0], time_constant: 60.0, sigma: 0.05, max_speed: 0.5}
comm:
  channels:
    - name: state
      graph: {type: ring, pinned: [1, 5, 9, 13], bidirectional: true}
      delay: {type: acoustic, sound_speed: 1500.0, processing_s: 0.2}
      loss: {type: gilbert_elliott, p_good_to_bad: 0.02, p_bad_to_good: 0.3, loss_good: 0.01, loss_bad: 0.8}
      range_limit: 60.0
      max_age_steps: 20
      cost_per_transmission: 0.01
sensing: {range: 25.0, k_obstacles: 2, position_scale: 10.0}
collision_radius: 1.0
vehicle_radius: 0.5
terminate_on_collision: false

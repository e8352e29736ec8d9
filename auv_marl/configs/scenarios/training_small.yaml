# A cheap scenario for learning event-trigger policies: three kinematic AUVs in a ring
# behind a virtual leader on a circle; only auv_1 hears the leader, the others rely on their
# neighbours' broadcasts over a delayed, lossy channel.
name: training_small
paper: "training scenario (no paper): trigger learning on a chain topology"
description: >
  Chain topology leader -> auv_1 -> auv_2 -> auv_3: downstream agents estimate the leader from
  their predecessor's held message, so every skipped transmission costs accuracy downstream.
  One-step delay, 5 % Bernoulli loss, a bounded disturbance. Use n_followers=N to resize.
dt: 0.1
max_steps: 200
seed: 0
leader:
  kind: virtual
  reference: {type: circle, center: [0.0, 0.0, -5.0], radius: 20.0, angular_rate: 0.05}
team:
  - model: kinematic_auv
    count: 3
    initial_low: [15.0, -8.0, -7.0, 0.5]
    initial_high: [25.0, 2.0, -3.0, 2.5]
    disturbance: {type: empc, c0: 0.1}
formation: {type: ring, radius: 4.0}
comm:
  channels:
    - name: state
      graph: {type: chain, pinned: [1]}
      delay: {type: fixed, n_steps: 1}
      loss: {type: bernoulli, p: 0.05}
      cost_per_transmission: 0.0
sensing: {range: 20.0, k_obstacles: 2, position_scale: 5.0}
collision_radius: 0.8
vehicle_radius: 0.3
terminate_on_collision: false
reward: {formation: 1.0, comm: 0.2, effort: 0.01, formation_cap: 20.0, team_share: 1.0}

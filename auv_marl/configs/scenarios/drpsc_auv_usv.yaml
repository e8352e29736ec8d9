# DRPSC ([DRPSC]): heterogeneous team, one underactuated AUV (DRPSC parameters) under the
# virtual leader and four CyberShip II USVs in a square around it; model uncertainty 10 % /
# 20 %, the paper's disturbances, saturation +-300.
name: drpsc_auv_usv
paper: "DRPSC ([DRPSC]), Liu et al., JMSE 2025, 13, 1428"
description: >
  Virtual leader [8 cos(0.02 t), 8 sin(0.02 t), z_L(t), heading 0.001 t]; 350 s at 0.01 s.
  Topology (Fig. 3 is not recoverable from the text): the leader pins the AUV (node 1) and
  USV 2; undirected links 1-2, 2-3, 3-4, 4-5 (a chain), which contains a spanning tree rooted
  at the leader (Assumption 1).
dt: 0.01
max_steps: 35000
seed: 0
integrator: {method: rk4, substeps: 1}
leader:
  kind: virtual
  reference: {type: drpsc_circle}
# Initial states: §5.1's printed ones with the lost signs restored (docs/scenarios/
# drpsc_auv_usv.md): depth 10 -> z = -10 (z up), theta = pi/10 nose down (the leader dives),
# psi = pi/8; USV y signs from the square of offsets (-1, 1), (1, 1), (1, -1), (-1, -1) around
# the leader at (8, 0); USV (u, v, r) = [1, 0.2, 0.01] ([1, 0.1, 0.01] for USV2).
# Every table in docs/baselines/drpsc.md is measured with the values below.
team:
  - model: auv5
    preset: drpsc
    count: 1
    uncertainty: 0.1
    initial_states:
      - [7.21, 0.85, -10.0, 0.3141592653589793, 0.39269908169872414, 0.0, 0.0, 0.0, 0.0, 0.0]
    disturbance: {type: drpsc_auv}
  - model: usv3
    preset: cybership2
    count: 4
    uncertainty: 0.2
    initial_states:
      - [6.2, 1.2, 0.04908738521234052, 1.0, 0.2, 0.01]
      - [9.4, 0.9, 0.04908738521234052, 1.0, 0.1, 0.01]
      - [8.6, -1.6, 0.04908738521234052, 1.0, 0.2, 0.01]
      - [6.5, -1.9, 0.04908738521234052, 1.0, 0.2, 0.01]
    disturbance: {type: drpsc_usv}
formation: {type: drpsc}
comm:
  channels:
    - name: state
      graph:
        adjacency:
          - [0, 1, 0, 0, 0]
          - [1, 0, 1, 0, 0]
          - [0, 1, 0, 1, 0]
          - [0, 0, 1, 0, 1]
          - [0, 0, 0, 1, 0]
        pinning: [1, 1, 0, 0, 0]
sensing: {range: 20.0, k_obstacles: 0, position_scale: 5.0, velocity_scale: 1.0}
collision_radius: 0.5
vehicle_radius: 0.3
terminate_on_collision: false

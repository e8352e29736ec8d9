# LMI ([LMI]): leader + 5 feedback-linearized AUVs (discrete double integrators), separate
# position and velocity topologies with time-varying delays, spiral leader path.
name: lmi_spiral_delay
paper: "LMI ([LMI]), Yue et al., JMSE 2023, 11, 1362"
description: >
  T = 0.5 s, k = 1..2000. Position topology L_p with pinning L_p0 = diag(1,1,0,0,0), velocity
  topology L_v with L_v0 = diag(0,0,1,1,1) (signs reconstructed). Delays are 0 for t < 4 s,
  then tau_p = 1 + cos(pi t / 2), tau_v = 1 + sin(pi t / 2) steps (m = 0, M = 2). Initial
  follower states were drawn once (numpy default_rng(0)) from the paper's ranges
  x in [-100, 100], y in [-50, 50], z in [-10, 0], theta in [-pi/18, pi/18], psi in (0, pi),
  speed 0.5 m/s along psi.
dt: 0.5
max_steps: 2000
seed: 0
integrator: {method: rk4, substeps: 1}
leader:
  kind: virtual
  reference: {type: lmi_spiral}
team:
  - model: double_integrator_auv
    count: 5
    initial_states:
      - [27.392, -23.021, -9.590, -0.1688, 2.5550, -0.4164, 0.2768, 0.0, 0.0, 0.0]
      - [82.551, 10.664, -2.705, 0.0152, 2.9376, -0.4896, 0.1013, 0.0, 0.0, 0.0]
      - [63.171, -49.726, -1.426, -0.1628, 2.2923, -0.3302, 0.3754, 0.0, 0.0, 0.0]
      - [-64.869, 36.318, -4.585, -0.0699, 1.3279, 0.1203, 0.4853, 0.0, 0.0, 0.0]
      - [-94.336, -37.572, -3.294, 0.0514, 1.9333, -0.1773, 0.4675, 0.0, 0.0, 0.0]
formation: {type: lmi}
comm:
  channels:
    - name: position
      graph:
        laplacian:
          - [0, 0, 0, 0, 0]
          - [0, 0, 0, 0, 0]
          - [-1, 0, 1, 0, 0]
          - [-1, 0, 0, 1, 0]
          - [0, -1, 0, 0, 1]
        leader_pinning: [1, 1, 0, 0, 0]
      delay: {type: time_varying, offset: 1.0, amplitude: 1.0, angular_frequency: 1.5707963267948966, phase: 0.0, start_time: 4.0}
      max_age_steps: 2
    - name: velocity
      graph:
        laplacian:
          - [1, 0, -1, 0, 0]
          - [0, 1, 0, -1, 0]
          - [0, 0, 0, 0, 0]
          - [0, 0, 0, 0, 0]
          - [0, 0, 0, -1, 1]
        leader_pinning: [0, 0, 1, 1, 1]
      delay: {type: time_varying, offset: 1.0, amplitude: 1.0, angular_frequency: 1.5707963267948966, phase: -1.5707963267948966, start_time: 4.0}
      max_age_steps: 2
sensing: {range: 50.0, k_obstacles: 0, position_scale: 100.0, velocity_scale: 2.0}
collision_radius: 1.0
vehicle_radius: 0.5
terminate_on_collision: false
reward: {formation_cap: 200.0}
baseline:
  k_p: 0.002
  k_v: 0.08
  alpha1: 0.136

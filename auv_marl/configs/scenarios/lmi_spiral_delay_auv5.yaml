# LMI ([LMI]) on the nonlinear plant: lmi_spiral_delay with the fully actuated 5-DOF AUV
# (WL-2) and an inner computed-torque loop 10x faster than the consensus sampling.
name: lmi_spiral_delay_auv5
paper: "LMI ([LMI]), Yue et al., JMSE 2023, 11, 1362"
description: >
  lmi_spiral_delay (same leader, topologies, offsets, initial poses, surge 0.5 m/s) with the
  auv5_full WL-2 model. The env steps at dt = T/10 = 0.05 s; the consensus law samples every
  T = 0.5 s (baseline.sampling_period) and only then transmits, the leader broadcasts every
  10 steps, and the computed-torque map runs every env step. Delays are encoded in env steps
  so that a message sent at sample k is first seen at sample k + tau(k) with the paper's
  tau_p = floor(1 + cos(pi t / 2)), tau_v = floor(1 + sin(pi t / 2)) periods: the env delay
  floor(1 + 10 cos(pi t / 2)) steps lies in (10 (tau - 1), 10 tau] (0 for tau = 0).
  max_age_steps 20 = M (2 periods) in env steps.
dt: 0.05
max_steps: 20000
seed: 0
integrator: {method: rk4, substeps: 1}
leader:
  kind: virtual
  reference: {type: lmi_spiral}
  transmit_period_steps: 10
team:
  - model: auv5_full
    preset: wl2
    count: 5
    initial_states:
      - [27.392, -23.021, -9.590, -0.1688, 2.5550, 0.5, 0.0, 0.0, 0.0, 0.0]
      - [82.551, 10.664, -2.705, 0.0152, 2.9376, 0.5, 0.0, 0.0, 0.0, 0.0]
      - [63.171, -49.726, -1.426, -0.1628, 2.2923, 0.5, 0.0, 0.0, 0.0, 0.0]
      - [-64.869, 36.318, -4.585, -0.0699, 1.3279, 0.5, 0.0, 0.0, 0.0, 0.0]
      - [-94.336, -37.572, -3.294, 0.0514, 1.9333, 0.5, 0.0, 0.0, 0.0, 0.0]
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
      delay: {type: time_varying, offset: 1.0, amplitude: 10.0, angular_frequency: 1.5707963267948966, phase: 0.0, start_time: 4.0}
      max_age_steps: 20
    - name: velocity
      graph:
        laplacian:
          - [1, 0, -1, 0, 0]
          - [0, 1, 0, -1, 0]
          - [0, 0, 0, 0, 0]
          - [0, 0, 0, 0, 0]
          - [0, 0, 0, -1, 1]
        leader_pinning: [0, 0, 1, 1, 1]
      delay: {type: time_varying, offset: 1.0, amplitude: 10.0, angular_frequency: 1.5707963267948966, phase: -1.5707963267948966, start_time: 4.0}
      max_age_steps: 20
sensing: {range: 50.0, k_obstacles: 0, position_scale: 100.0, velocity_scale: 2.0}
collision_radius: 1.0
vehicle_radius: 0.5
terminate_on_collision: false
reward: {formation_cap: 200.0}
baseline:
  k_p: 0.002
  k_v: 0.08
  alpha1: 0.136
  sampling_period: 0.5

# LYAP-OPT ([LYAP-OPT], "Point Stabilization"): the fully actuated 5-DOF AUV is driven to a
# fixed pose by the Lyapunov PD law with restoring-force compensation.
name: point_stabilization_auv5
paper: "LYAP-OPT ([LYAP-OPT]), point stabilization of a fully actuated AUV"
description: >
  One auv5_full (WL-2 parameters, no disturbance, no current) starts at rest at a random pose
  in a 20 m box around the target, pitched by up to 0.3 rad and turned by up to 1.5 rad; the
  target pose eta_d = [0, 0, -10, 0, 0] is the position and heading of a virtual leader that
  does not move (a line reference with zero velocity). The point_stabilization policy
  applies tau = -J(eta)^T K_P (eta - eta_d) - K_D nu + g(eta).
dt: 0.05
max_steps: 1200
seed: 0
integrator: {method: rk4, substeps: 1}
leader:
  kind: virtual
  reference: {type: line, start: [0.0, 0.0, -10.0], velocity: [0.0, 0.0, 0.0], heading: 0.0}
team:
  - model: auv5_full
    preset: wl2
    count: 1
    initial_low: [-10.0, -10.0, -20.0, -0.3, -1.5]
    initial_high: [10.0, 10.0, 0.0, 0.3, 1.5]
formation: {type: fixed, offsets: [[0.0, 0.0, 0.0]]}
comm:
  channels:
    - name: state
      graph: {type: star}
sensing: {range: 20.0, k_obstacles: 0}
collision_radius: 0.5
vehicle_radius: 0.5
terminate_on_collision: false
reward: {formation: 1.0, comm: 0.0, effort: 0.01}

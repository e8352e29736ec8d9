# Single-vehicle tracking (Gymnasium view ``auv_marl/Tracking-v0``): one kinematic AUV follows
# a virtual leader on a descending helix past three obstacles placed next to the path.
name: tracking_single
paper: "tracking scenario (no paper): one vehicle, helix reference, obstacles"
description: >
  Virtual leader on the helix [15 cos(0.1 t), 15 sin(0.1 t), -10 - 0.05 t] (tangent heading);
  the single kinematic AUV must sit on the leader (offset 0) and starts at a random pose near
  the start of the path. Two spheres and a vertical cylinder have their centres / axis
  2-2.5 m beside the path (surfaces 1.0-1.5 m from it); touching one (clearance below
  vehicle_radius) ends the episode. The AUV hears the leader directly (star graph) and has no
  neighbours, so its transmit component has no effect, and the comm weight is 0.
dt: 0.1
max_steps: 300
seed: 0
leader:
  kind: virtual
  reference: {type: helix, center: [0.0, 0.0, -10.0], radius: 15.0, angular_rate: 0.1, climb_rate: -0.05}
team:
  - model: kinematic_auv
    count: 1
    initial_low: [12.0, -4.0, -12.0, 0.8]
    initial_high: [18.0, 4.0, -8.0, 2.4]
formation: {type: fixed, offsets: [[0.0, 0.0, 0.0]]}
obstacles:
  - {type: sphere, center: [9.46, 14.73, -10.5], radius: 1.5}
  - {type: cylinder, center_xy: [-5.2, 11.37], z_min: -25.0, z_max: 0.0, radius: 1.0}
  - {type: sphere, center: [-15.4, 7.3, -11.35], radius: 1.0}
comm:
  channels:
    - name: state
      graph: {type: star}
sensing: {range: 20.0, k_obstacles: 3, position_scale: 5.0}
collision_radius: 0.8
vehicle_radius: 0.5
terminate_on_collision: true
reward: {formation: 1.0, obstacle: 1.0, collision: 10.0, comm: 0.0, effort: 0.01}

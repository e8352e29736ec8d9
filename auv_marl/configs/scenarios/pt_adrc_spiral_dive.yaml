# PT-ADRC ([PT-ADRC]): four underactuated 5-DOF AUVs (WL-2 parameters) in a spiral dive with
# rotating formation offsets, saturation +-200 and the paper's disturbances.
name: pt_adrc_spiral_dive
paper: "PT-ADRC ([PT-ADRC]), Yao et al., JMSE 2025, 13, 1607"
description: >
  Virtual target x0 = 7 cos(0.1 t) - 27, y0 = 7 sin(0.1 t), depth 0.1 t + 2 (reconstructed);
  offsets delta_i = [+-2 cos(t/10), +-2 sin(t/10), +-1]; initial poses of Table 2 with
  theta = 0, psi = pi/2. The communication graph of the paper's Fig. 3 is not recoverable from
  the text; we use a directed chain leader -> 1 -> 2 -> 3 -> 4 (a rooted spanning tree, as the
  paper's Assumption requires).
dt: 0.01
max_steps: 4000
seed: 0
integrator: {method: rk4, substeps: 1}
leader:
  kind: virtual
  reference: {type: pt_adrc_spiral_dive}
team:
  - model: auv5
    preset: wl2
    count: 4
    initial_states:
      - [-22.5, 0.8, -0.5, 0.0, 1.5707963267948966]
      - [-22.3, 0.6, -3.2, 0.0, 1.5707963267948966]
      - [-17.7, 0.6, -0.3, 0.0, 1.5707963267948966]
      - [-17.8, 0.5, -2.8, 0.0, 1.5707963267948966]
    disturbance: {type: pt_adrc}
formation: {type: pt_adrc}
comm:
  channels:
    - name: state
      graph: {type: chain, pinned: [1]}
sensing: {range: 20.0, k_obstacles: 0, position_scale: 5.0, velocity_scale: 2.0}
collision_radius: 0.3
vehicle_radius: 0.3
terminate_on_collision: false
baseline:
  T_c: 6.0

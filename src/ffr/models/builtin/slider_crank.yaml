# Flexible slider-crank (Jonker 1988, the paper's Ref. 9, validation case 1 of Section II.C):
# a rigid crank of 0.15 m driven at a constant 150 rad/s (its tip A is prescribed on the circle),
# a steel connector of 0.3 m (E = 2e11 Pa, rho = 7800 kg/m^3, circular section of radius
# 0.006 m: the paper's "0.3 mm" is a typo) in two beam elements with the floating frame at the
# midpoint M, and a frictionless slider B of half the connector's mass on the x axis.
# Crank and connector are aligned at t = 0 and start on the rigid-body trajectory (connector
# turning at -75 rad/s about B). Planar: out-of-plane coordinates are fixed.
# Provenance and the open questions (section radius vs diameter in later reproductions) are in
# docs/references.md section 1.
name: slider_crank
description: Flexible slider-crank, rigid crank at 150 rad/s, steel connector in two elements
inertia: consistent
integrator: {dt: 2.0e-5, rho_inf: 0.9, tol: 1.0e-10, max_iter: 25}
t_end: 0.1
sections:
  steel: {shape: circle, radius: 0.006, E: 2.0e+11, rho: 7800.0, poisson: 0.3}
nodes:
  - {name: A, position: [0.15, 0.0, 0.0]}
  - {name: M, position: [0.30, 0.0, 0.0]}
  - {name: B, position: [0.45, 0.0, 0.0]}
bodies:
  - {name: connector, type: beam, nodes: [A, M, B], section: steel, elements_per_segment: 1,
     modes: 0, frame: 1, up: [0.0, 0.0, 1.0]}
masses:
  # half the connector mass: 0.5 * 7800 * pi * 0.006^2 * 0.3
  - {node: B, mass: 0.13232}
constraints:
  - {node: A, fix: [z, rx, ry]}
  - {node: M, fix: [z, rx, ry]}
  - {node: B, fix: [y, z, rx, ry]}
prescribed:
  # x_A = 0.15 cos(150 t), y_A = 0.15 sin(150 t): the rigid crank's tip
  - {node: A, translation: {component: x, function: {kind: sinusoid, amplitude: 0.15, omega: 150.0, phase: 1.5707963267948966}}}
  - {node: A, translation: {component: y, function: {kind: sinusoid, amplitude: 0.15, omega: 150.0, phase: 0.0}}}
initial:
  velocities:
    - {node: A, velocity: [0.0, 22.5, 0.0], angular_velocity: [0.0, 0.0, -75.0]}
    - {node: M, velocity: [0.0, 11.25, 0.0], angular_velocity: [0.0, 0.0, -75.0]}
    - {node: B, velocity: [0.0, 0.0, 0.0], angular_velocity: [0.0, 0.0, -75.0]}
outputs: {track_node: M}

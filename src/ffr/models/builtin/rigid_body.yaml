# One free rigid body (a node with mass and a full inertia tensor) spinning torque-free, for
# conservation checks: kinetic energy, inertial angular momentum and linear momentum must stay
# constant (Euler's equations, the paper's Eqs. 25-26). Numbers are chosen for the test, not
# taken from a source: the tensor has products of inertia, so its principal axes are not the
# node axes (principal moments 1.990, 2.971, 4.039 kg m^2), and the initial spin is mostly
# about the node y axis, near the intermediate principal axis, so the body tumbles.
name: rigid_body
description: Torque-free asymmetric rigid body with an initial tumble, for conservation checks
inertia: consistent
integrator: {dt: 1.0e-3, rho_inf: 0.9, tol: 1.0e-12, max_iter: 25}
t_end: 20.0
nodes:
  - {name: body, position: [0.0, 0.0, 0.0]}
masses:
  - {name: body, node: body, mass: 10.0,
     inertia: [[2.0, 0.1, 0.0], [0.1, 3.0, -0.2], [0.0, -0.2, 4.0]]}
initial:
  velocities:
    - {node: body, velocity: [0.1, 0.0, 0.0], angular_velocity: [0.05, 1.0, 0.02]}
outputs: {track_node: body}

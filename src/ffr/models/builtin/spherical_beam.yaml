# Spherical-jointed 3D beam of Cardona (2000), restated in Singh, Mooij & Gransden (2019),
# Sec. II.C, test case 2; numbers and their provenance in docs/references.md section 2 and
# ffr.validation.reference_data.SPHERICAL_BEAM_CARDONA.
#
# Unit reading (docs/references.md): the printed data are read in the consistent mm-tonne-s
# system (N, N mm, s), converted here to SI:
#   length 141.42 mm      -> 0.14142 m   (joint at the origin, tip at (0.1, 0.1, 0) m: ASSUMED,
#                                          the initial orientation was not found; 141.42 = 100 sqrt 2)
#   area 9 mm^2, I 6.75 mm^4 -> a 3 mm x 3 mm solid square (3^4/12 = 6.75), side 0.003 m
#   density 7.8e-3 t/mm^3 -> 7.8e9 kg/m^3 (not steel: the benchmark is not a physical material)
#   E 2.1e6 N/mm^2        -> 2.1e12 Pa
#   torque 200 N mm       -> 0.2 N m about the vertical (z), at the joint, for 0 <= t < 10.2 s
#   tip force 100 N       -> 100 N vertical; its duration was not found: 1 ms is ASSUMED
# Poisson's ratio is not given; 0.3 is ASSUMED (it only sets the torsional stiffness).
# Rigid-body check: omega_z(10.2 s) = 0.2 * 10.2 / (m L^2 / 3) = 0.03082 rad/s with m = 9928 kg.
name: spherical_beam
description: Cardona's spherical-jointed beam, two elements, torque about z for 10.2 s then a vertical tip impulse
inertia: consistent
# Newton tolerance 1e-8 m/s, rad/s: a millionth of the rates in this model (~0.03 rad/s, tip
# ~4 mm/s); a tighter one only adds iterations (and stagnated at ~1e-9 after the tip impulse in
# an earlier engine version)
integrator: {dt: 1.0e-3, rho_inf: 0.9, tol: 1.0e-8, max_iter: 25}
t_end: 20.0
sections:
  cardona: {shape: square, side: 0.003, E: 2.1e+12, rho: 7.8e+9, poisson: 0.3}
nodes:
  - {name: O, position: [0.0, 0.0, 0.0]}
  - {name: M, position: [0.05, 0.05, 0.0]}
  - {name: T, position: [0.1, 0.1, 0.0]}
bodies:
  # one superelement with the floating frame on the joint node; its two segments are the two
  # beam elements of the benchmark (no interior nodes, so no modes to keep)
  - {name: beam, type: beam, nodes: [O, M, T], section: cardona, elements_per_segment: 1, modes: 0,
     frame: 0, up: [0.0, 0.0, 1.0]}
constraints:
  # spherical joint to inertial space: the joint point cannot move, the beam turns freely about it
  - {node: O, fix: translation}
loads:
  - {name: spin_torque, node: O, torque: [0.0, 0.0, 0.2], frame: inertial, window: [0.0, 10.2]}
  - {name: tip_impulse, node: T, force: [0.0, 0.0, 100.0], frame: inertial,
     function: {kind: pulse, amplitude: 1.0, t0: 10.2, duration: 1.0e-3}}
outputs: {track_node: O}

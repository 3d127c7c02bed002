# A clamped steel cantilever for frequency and static checks against Euler-Bernoulli theory.
# Steel: E = 2.1e11 Pa, rho = 7850 kg/m^3, Poisson 0.3 (handbook values); solid square
# 10 mm x 10 mm, length 1 m. Clamped-free bending: omega_n = (beta_n L)^2 sqrt(EI/(rho A L^4)),
# beta_n L = 1.875104, 4.694091, 7.854757 (docs/references.md section 4), so
# f_1 = 8.3552 Hz, f_2 = 52.361 Hz, f_3 = 146.61 Hz for this beam.
# Torsion f_k = (2k-1)/(4L) sqrt(G J/(rho Ip)) = 736.5, 2209 Hz and axial f_k = (2k-1)/(4L) sqrt(E/rho)
# = 1293, 3879 Hz (J = 0.1406 a^4, Ip = a^4/6, G = E/2.6).
# One superelement, 20 beam elements, 48 fixed-interface modes (Craig-Bampton): every fixed-interface
# mode below 10.5 kHz, eight times the first axial frequency, so that the clamped-clamped torsion
# and axial modes are in the basis. Measured against beam theory (`ffr-sim inspect cantilever`):
# bending 1-6 within 4e-4, torsion 3.0e-4 / 2.7e-3, axial 4.2e-4 / 3.9e-3 (the 20-element limit with
# every mode kept: 2.6e-4 / 2.3e-3). With 8 modes only the static twist and stretch shapes were left
# for torsion and axial, and both came out 10 % high.
# A 1 N tip load in z, switched on smoothly over 20 ms (a sixth of the first period), makes the
# beam vibrate about the static deflection P L^3 / (3 E I) = 1.905 mm; the linearised
# frequencies (`ffr-sim modes`) do not depend on it.
name: cantilever
description: Clamped steel cantilever, 1 m, 10 mm square, 20 elements with 48 Craig-Bampton modes
inertia: consistent
integrator: {dt: 1.0e-3, rho_inf: 0.9, tol: 1.0e-10, max_iter: 25}
t_end: 2.0
sections:
  steel: {shape: square, side: 0.01, E: 2.1e+11, rho: 7850.0, poisson: 0.3}
nodes:
  - {name: root, position: [0.0, 0.0, 0.0]}
  - {name: tip, position: [1.0, 0.0, 0.0]}
bodies:
  - {name: beam, type: beam, nodes: [root, tip], section: steel, elements_per_segment: 20, modes: 48}
constraints:
  - {node: root, fix: all}
loads:
  - {name: tip_load, node: tip, force: [0.0, 0.0, 1.0],
     function: {kind: smooth_step, start: 0.0, end: 1.0, t0: 0.0, t1: 0.02}}
outputs: {track_node: tip}

# Spin-up beam of Kane, Ryan & Banerjee (1987): a cantilever on a hub whose rotation about the
# vertical is prescribed. Numbers and provenance in docs/references.md section 3 and
# ffr.validation.reference_data.SPIN_UP_BEAM_KANE (the paper itself was not available; the data are those
# of its code reproductions, luizpancini/AeroBeams.jl test/examples/spinupRobotArm.jl):
#   length 10 m, root on the spin axis (no hub radius), beam along x
#   EI = 1.4e4 N m^2, EA = 2.8e7 N, rho A = 1.2 kg/m, rho I = 6e-4 kg m, i.e.
#   E = 7e10 Pa, rho = 3000 kg/m^3, A = 4e-4 m^2, Iy = Iz = 2e-7 m^4 (decomposition ASSUMED)
#   J = Iy + Iz = 4e-7 m^4 (ASSUMED; torsion is not excited by in-plane spin-up)
#   rate: Omega_s/T (t - T/(2 pi) sin(2 pi t/T)) for t < T, Omega_s after; Omega_s = 6 rad/s, T = 15 s
# First non-rotating cantilever frequency 3.798 rad/s: a model without geometric stiffening
# diverges once the rate passes it; the stiffened in-plane frequency at 6 rad/s is 4.62 rad/s.
name: spin_up_beam
description: Kane-Ryan-Banerjee spin-up beam, 10 m, hub rotation ramped to 6 rad/s over 15 s
inertia: consistent
integrator: {dt: 1.0e-3, rho_inf: 0.9, tol: 1.0e-10, max_iter: 25}
t_end: 20.0
sections:
  kane: {A: 4.0e-4, Iy: 2.0e-7, Iz: 2.0e-7, J: 4.0e-7, E: 7.0e+10, rho: 3000.0, poisson: 0.3}
nodes:
  - {name: hub, position: [0.0, 0.0, 0.0]}
  - {name: tip, position: [10.0, 0.0, 0.0]}
bodies:
  # ten 2-node beam bodies hub -> beam_1 -> ... -> beam_9 -> tip; the first lists the hub node,
  # so the root is rigidly attached to the hub
  - {name: beam, type: beam_chain, nodes: [hub, tip], elements: 10, section: kane}
constraints:
  - {node: hub, fix: translation}
prescribed:
  - {node: hub, rotation: {axis: [0.0, 0.0, 1.0],
                           function: {kind: smooth_ramp, rate: 6.0, ramp_time: 15.0}}}
outputs: {track_node: tip}

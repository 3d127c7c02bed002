# The e.deorbit chaser of Singh, Mooij & Gransden (2019), Section III: hub inertia Eq. (18)
# diag(1521, 1322, 560) kg m^2 about the hub point, one 2.9 m / 25 kg solar panel along +y as a
# 0.03 m square beam (density = panel mass / beam volume), Young's modulus from Table 1 for the
# element count (case 1: 1 element, 1.71e11 Pa). Orbit frozen: the hub point is fixed, its
# orientation free. Table 1's torque-free run starts at 2 deg/s about all three axes.
# hub_model: rigid (default; the hub node carries J_cha minus the panel's share) or lumped
# (the paper's per-axis point masses of Eq. 23 on the node next to the joint).
template: satellite
name: chaser
description: e.deorbit chaser with its 2.9 m panel (Table 1 case 1), torque-free at 2 deg/s
model: chaser
hub_model: rigid
inertia: consistent
panel_elements: 1
initial_rates_deg_s: [2.0, 2.0, 2.0]
integrator: {dt: 1.0e-3, rho_inf: 0.9}
t_end: 30.0

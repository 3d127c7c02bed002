# The docked stack (Envisat + chaser) of Singh, Mooij & Gransden (2019), Section III: inertia
# Eq. (20) diag(130521, 27282, 134251) kg m^2, Envisat's 14.2 m / 338 kg panel along +y in five
# elements, the chaser's 2.9 m / 25 kg panel along -y in one, both with the Table 1 case 1
# properties (E = 1.71e11 Pa, 0.03 m square beam). The paper's 413 kg of flexible mass does not
# equal 338 + 25 = 363 kg; the panel masses are parameters (envisat_panel_mass, chaser_panel_mass).
# Tumbling at 3.5 deg/s about all axes (the paper's worst case).
template: satellite
name: stack
description: Envisat + chaser stack, 14.2 m and 2.9 m panels, tumbling at 3.5 deg/s
model: stack
hub_model: rigid
inertia: consistent
envisat_elements: 5
chaser_elements: 1
initial_rates_deg_s: [3.5, 3.5, 3.5]
integrator: {dt: 1.0e-3, rho_inf: 0.9}
t_end: 30.0

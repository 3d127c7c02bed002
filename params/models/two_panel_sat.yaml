# A user's own spacecraft, written from params/models/README.md: a 900 kg hub with two 6 m solar
# panels on opposite sides (+y and -y), each 10 kg/m. The README's "Your own spacecraft" section
# walks through this file; docs/parameters.md lists every key.
name: two_panel_sat
description: 900 kg hub, inertia diag(800, 700, 500) kg m^2, two 6 m panels of 10 kg/m along +y and -y
inertia: consistent
t_end: 60.0
integrator: {dt: 1.0e-3, rho_inf: 0.9}

sections:
  # Aluminium (E = 70 GPa, rho = 2700 kg/m^3) with A = 10 / 2700 m^2, so rho A = 10 kg/m. The soft
  # bending (E Iz = 3500 N m^2, tip moving along x) puts the panel's clamped first bending at
  # 1.875^2 / (2 pi L^2) sqrt(E Iz / (rho A)) = 0.29 Hz; bending along z (Iy) is 100 times stiffer.
  panel:
    shape: properties
    E: 7.0e10
    rho: 2700.0
    A: 3.7037e-3
    Iz: 5.0e-8
    Iy: 5.0e-6
    J: 1.0e-7

nodes:
  - {name: hub, position: [0.0, 0.0, 0.0]}
  # the panel roots sit on the hub's faces, 1 m from its centre; they are rigid points of the hub
  - {name: root_plus_y, position: [0.0, 1.0, 0.0]}
  - {name: root_minus_y, position: [0.0, -1.0, 0.0]}
  - {name: tip_plus_y, position: [0.0, 7.0, 0.0]}
  - {name: tip_minus_y, position: [0.0, -7.0, 0.0]}

links:
  - {node: root_plus_y, to: hub}
  - {node: root_minus_y, to: hub}

bodies:
  # up: the local y axis of each beam section points along the inertial x axis, so Iz (bending in
  # the local x-y plane) is the stiffness for the tip moving along x
  - {name: panel_plus_y, type: beam, nodes: [root_plus_y, tip_plus_y], section: panel, elements_per_segment: 6,
     modes: 4, up: [1.0, 0.0, 0.0]}
  - {name: panel_minus_y, type: beam, nodes: [root_minus_y, tip_minus_y], section: panel, elements_per_segment: 6,
     modes: 4, up: [1.0, 0.0, 0.0]}

masses:
  # the hub: a rigid body on the hub node, its centre of mass there; principal inertia about it, kg m^2
  - {name: hub_body, node: hub, mass: 900.0, inertia: [800.0, 700.0, 500.0]}

outputs:
  track_node: hub

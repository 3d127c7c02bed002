"""Reference numbers for the validation suite, each with the place it comes from.

Plain data, no computation at import beyond building the tables. Every entry is a
:class:`ReferenceValue` whose ``status`` says how far it can be trusted:

* ``"published"``: printed in a paper, book or benchmark statement (the source names it);
* ``"code"``: read from an open-source code or benchmark file that reproduces the case
  (repository and path named);
* ``"derived"``: worked out from other entries by the formula in ``source`` (rigid-body
  or Euler-Bernoulli hand calculation); not a published result, but a result the engine
  must reproduce because it follows from the stated data by elementary mechanics;
* ``"assumed"``: a reading chosen where the sources are silent or inconsistent; the
  ``source`` says what was chosen and why.

Numbers that were searched for and not found are listed in :data:`NOT_FOUND`; nothing
there has a value, on purpose. The narrative, with unit reasoning, is docs/references.md.

Units are SI unless the key ends in a unit suffix or the entry's ``unit`` says otherwise
(the Cardona beam is stated in a millimetre system, see :data:`SPHERICAL_BEAM_CARDONA`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

Status = Literal["published", "code", "derived", "assumed"]


@dataclass(frozen=True)
class ReferenceValue:
    """One reference number with its unit, provenance and trust level."""

    value: float
    unit: str
    source: str
    status: Status


_SINGH = (
    "Singh, Mooij & Gransden (2019), Sec. II.C, test case 1 (the paper's Ref. 9 is "
    "Jonker 1988, PhD thesis, TU Delft)"
)
_SIMEON_IVP = (
    "Simeon, B., 'Modelling a flexible slider crank mechanism by a mixed system of DAEs "
    "and PDEs', Math. Modelling of Systems 2:1-18 (1996; 1995 in the file's comment); "
    "data set as coded in the IVP "
    "Test Set for IVP solvers (Univ. Bari), problem 'crank', file crank.f, subroutine "
    "RESMBS (parameter block), INIT and SOLN; mirrored by R package deTestSet (ex_crank) "
    "and SciMLBenchmarks DAE/slider_crank"
)
_BRUGNOLI = (
    "andreabrugnoli/PHD_github, slider-crank scripts of A. Brugnoli's port-Hamiltonian "
    "floating-frame work (cf. Brugnoli et al., 'Port-Hamiltonian flexible multibody "
    "dynamics', Multibody Syst. Dyn. 51:343-375, 2021): L_crank = 0.15, L_coupler = 0.3, "
    "d = 0.006 used as a DIAMETER (A = pi d^2/4), rho = 7870, E = 200e9, omega_cr = 150, "
    "slider mass 0.5 * coupler mass, crank at constant speed from t = 0"
)

# ---------------------------------------------------------------------------------------
# 1. Flexible slider-crank
# ---------------------------------------------------------------------------------------

SLIDER_CRANK_JONKER: dict[str, ReferenceValue] = {
    "crank_length": ReferenceValue(
        0.15, "m",
        "Not stated in Singh et al. (2019). 0.15 m in every reproduction found: "
        + _SIMEON_IVP + " (L1 = 0.15); " + _BRUGNOLI,
        "code",
    ),
    "connector_length": ReferenceValue(
        0.30, "m",
        _SINGH + ", printed as '0.3 mm' (a typo: 0.3 m); 0.30 m also in crank.f (L2) "
        "and the Brugnoli scripts",
        "published",
    ),
    "connector_section_radius": ReferenceValue(
        0.006, "m",
        _SINGH + ": circular section, radius 0.006 m. CONFLICT: the Brugnoli scripts use "
        "0.006 m as the diameter; Jonker's thesis itself was not available to settle it. "
        "Use the paper's radius for the paper reproduction and keep it a parameter",
        "published",
    ),
    "youngs_modulus": ReferenceValue(2.0e11, "Pa", _SINGH, "published"),
    "density": ReferenceValue(
        7800.0, "kg/m^3",
        _SINGH + " (crank.f and Brugnoli use 7870 kg/m^3)",
        "published",
    ),
    "slider_to_connector_mass_ratio": ReferenceValue(
        0.5, "-",
        _SINGH + "; same ratio in crank.f (M3 = M2/2) and the Brugnoli scripts",
        "published",
    ),
    "crank_speed": ReferenceValue(
        150.0, "rad/s",
        _SINGH + ": rigid crank, constant prescribed speed. crank.f prescribes "
        "phi1 = omega*t from t = 0 (a torque ramp over T1 is present but commented out); "
        "no speed ramp was found in any source for this benchmark",
        "published",
    ),
    "connector_mass_radius_reading": ReferenceValue(
        0.26465, "kg",
        "derived: rho * pi * r^2 * L with r = 0.006 m, rho = 7800, L = 0.3",
        "derived",
    ),
    "slider_mass_radius_reading": ReferenceValue(
        0.13232, "kg", "derived: half of connector_mass_radius_reading", "derived",
    ),
    "connector_first_pinned_pinned_bending_radius_reading": ReferenceValue(
        1665.9, "rad/s",
        "derived: pi^2 sqrt(EI/(rho A L^4)), I = pi r^4/4, r = 0.006 m (265.1 Hz); "
        "the crank speed is 0.09 of it",
        "derived",
    ),
    "connector_first_pinned_pinned_bending_diameter_reading": ReferenceValue(
        832.9, "rad/s",
        "derived: same formula with d = 0.006 m as diameter (132.6 Hz); crank speed "
        "is 0.18 of it",
        "derived",
    ),
}

SLIDER_CRANK_SIMEON_IVP: dict[str, ReferenceValue] = {
    # A different, fully documented variant of the same mechanism: rigid crank, flexible
    # rod of SQUARE 8 mm x 8 mm section modelled by 2 lateral sine modes and 2 axial nodes,
    # linear stiffness, no damping, no gravity, phi1 = 150 t exactly.
    "crank_length": ReferenceValue(0.15, "m", _SIMEON_IVP + " (L1)", "code"),
    "rod_length": ReferenceValue(0.30, "m", _SIMEON_IVP + " (L2)", "code"),
    "rod_section_width": ReferenceValue(0.008, "m", _SIMEON_IVP + " (BB)", "code"),
    "rod_section_height": ReferenceValue(0.008, "m", _SIMEON_IVP + " (HH)", "code"),
    "youngs_modulus": ReferenceValue(2.0e11, "Pa", _SIMEON_IVP + " (EE)", "code"),
    "density": ReferenceValue(7870.0, "kg/m^3", _SIMEON_IVP + " (RHO)", "code"),
    "crank_mass": ReferenceValue(0.36, "kg", _SIMEON_IVP + " (M1)", "code"),
    "rod_mass": ReferenceValue(0.151104, "kg", _SIMEON_IVP + " (M2 = RHO*BB*HH*L2)", "code"),
    "slider_mass": ReferenceValue(0.075552, "kg", _SIMEON_IVP + " (M3 = M2/2)", "code"),
    "crank_inertia": ReferenceValue(0.002727, "kg m^2", _SIMEON_IVP + " (J1)", "code"),
    "rod_inertia": ReferenceValue(0.0045339259, "kg m^2", _SIMEON_IVP + " (J2)", "code"),
    "crank_speed": ReferenceValue(150.0, "rad/s", _SIMEON_IVP + " (OMEGA)", "code"),
    "end_time": ReferenceValue(0.1, "s", _SIMEON_IVP + " (XEND)", "code"),
    "initial_slider_position": ReferenceValue(
        0.450016933, "m",
        _SIMEON_IVP + ", INIT ('close to smooth motion' initial values, crank and rod "
        "aligned at t = 0); INIT2 starts on the rigid trajectory (x3 = 0.45, all elastic "
        "coordinates zero) and, per its comment, leads to strong oscillations",
        "code",
    ),
    "rod_angle_at_end": ReferenceValue(
        -0.3311734987910881, "rad", _SIMEON_IVP + ", SOLN YEND(2) (phi2 at t = 0.1 s)", "code",
    ),
    "slider_position_at_end": ReferenceValue(
        0.1697373326718410, "m", _SIMEON_IVP + ", SOLN YEND(3) (x3 at t = 0.1 s)", "code",
    ),
    "midpoint_lateral_deflection_at_end": ReferenceValue(
        1.893192460247178e-4, "m",
        _SIMEON_IVP + ", SOLN YEND(4) = q1 at t = 0.1 s. The lateral ansatz is "
        "q1 sin(pi x/L) + q2 sin(2 pi x/L) (read from the KQ/MQ entries), so the midpoint "
        "lateral deflection equals q1. Valid for this 2-mode discretisation and the INIT "
        "initial values only",
        "code",
    ),
    "second_lateral_mode_amplitude_at_end": ReferenceValue(
        2.375751865617931e-5, "m", _SIMEON_IVP + ", SOLN YEND(5) (q2 at t = 0.1 s)", "code",
    ),
    "rod_first_lateral_frequency": ReferenceValue(
        1276.7, "rad/s",
        "derived: sqrt(KQ(1,1)/MQ(1,1)) of crank.f = pi^2 sqrt(EI/(rho A L^4)), "
        "I = b h^3/12",
        "derived",
    ),
}

# ---------------------------------------------------------------------------------------
# 2. Spherical-jointed 3D beam (Cardona 2000)
# ---------------------------------------------------------------------------------------

_CARDONA = (
    "Cardona, A., 'Superelements modelling in flexible multibody dynamics', Multibody "
    "Syst. Dyn. 4:245-266 (2000), as restated in Singh, Mooij & Gransden (2019), "
    "Sec. II.C, test case 2 (Cardona's paper itself was not available here)"
)
_MM_T_S = (
    "read in the consistent mm-tonne-s system (length mm, mass t, time s, force N, "
    "stress N/mm^2 = MPa, torque N mm), which keeps the stated 200 N mm, 100 N and "
    "10.2 s unchanged; the density label 'kg/mm^3' is then read as t/mm^3"
)

SPHERICAL_BEAM_CARDONA: dict[str, ReferenceValue] = {
    "length_mm": ReferenceValue(141.42, "mm", _CARDONA, "published"),
    "area_mm2": ReferenceValue(9.0, "mm^2", _CARDONA, "published"),
    "second_moment_mm4": ReferenceValue(
        6.75, "mm^4", _CARDONA + "; equals a 3 mm x 3 mm square (3^4/12)", "published",
    ),
    "density_t_per_mm3": ReferenceValue(
        7.8e-3, "t/mm^3",
        _CARDONA + " prints 7.8e-3 'kg/mm^3'; " + _MM_T_S + ". It is NOT steel "
        "(= 7.8e9 kg/m^3 in SI; steel is 7.8e-9 t/mm^3): the benchmark data are not "
        "a physical material in any standard unit system",
        "assumed",
    ),
    "youngs_modulus_n_per_mm2": ReferenceValue(
        2.1e6, "N/mm^2",
        _CARDONA + "; " + _MM_T_S + " (10x steel's 2.1e5 N/mm^2)",
        "published",
    ),
    "torque_n_mm": ReferenceValue(
        200.0, "N mm", _CARDONA + ": about the vertical axis, for t in [0, 10.2] s",
        "published",
    ),
    "torque_duration_s": ReferenceValue(10.2, "s", _CARDONA, "published"),
    "tip_impulse_force_n": ReferenceValue(
        100.0, "N",
        _CARDONA + ": vertical, at the tip, applied after the torque phase; its duration "
        "is NOT stated (see NOT_FOUND)",
        "published",
    ),
    "element_count": ReferenceValue(2.0, "-", _CARDONA, "published"),
    "mass_t": ReferenceValue(
        9.9277, "t", "derived: rho A L = 7.8e-3 * 9 * 141.42 (mm-t-s reading)", "derived",
    ),
    "inertia_about_vertical_horizontal_beam_t_mm2": ReferenceValue(
        66183.0, "t mm^2",
        "derived: m L^2/3 about a vertical axis through the joint, beam horizontal "
        "(slender rod, section rotary inertia neglected)",
        "derived",
    ),
    "rigid_rate_at_torque_end_horizontal_beam": ReferenceValue(
        0.030823, "rad/s",
        "derived: omega = M t / J_z = 200 * 10.2 / 66183 for a beam lying horizontal "
        "(e.g. joint at (0,0,0), tip at (100,100,0) mm, which would explain 141.42 = "
        "100 sqrt 2). Geometry ASSUMED: the initial orientation was not found. Rotation "
        "swept by then: 0.1572 rad. The first pinned-free bending frequency "
        "(beta L = 3.9266) is 10.95 rad/s, 355x this rate, so the elastic beam must follow "
        "the rigid value closely until the impulse",
        "derived",
    ),
    "rigid_rate_at_torque_end_beam_at_45_deg": ReferenceValue(
        0.061647, "rad/s",
        "derived: same formula with the beam in a vertical plane at 45 deg (J_z = m (L "
        "cos 45)^2/3 = 33092 t mm^2). Caution: then the vertical torque has a component "
        "along the beam axis, resisted only by the small torsional inertia, so the "
        "rigid-rod estimate does not hold for the axial spin",
        "derived",
    ),
    "first_pinned_free_bending_frequency": ReferenceValue(
        10.955, "rad/s",
        "derived: 3.9266^2 sqrt(EI/(rho A L^4)) in the mm-t-s reading",
        "derived",
    ),
}

# ---------------------------------------------------------------------------------------
# 3. Kane, Ryan & Banerjee (1987) spin-up beam
# ---------------------------------------------------------------------------------------

_KANE = (
    "Kane, Ryan & Banerjee, 'Dynamics of a cantilever beam attached to a moving base', "
    "J. Guidance 10(2):139-151 (1987) (paper not available here)"
)
_AEROBEAMS = (
    "luizpancini/AeroBeams.jl, test/examples/spinupRobotArm.jl: L = 10, "
    "EA = 2.8e7, GA = 1e7, GJ = EI = 1.4e4, rhoA = 1.2, rhoI = 6e-4, tau = 15, "
    "theta_dot = 2t/5 - (3/pi) sin(2 pi t/tau) for t <= tau, 6 after; root on the "
    "rotation axis (no hub radius); tf = 20 s. The file cites no paper; from memory (NOT "
    "verified from a stored source) the data set is the spin-up example of Simo & "
    "Vu-Quoc (1986, J. Appl. Mech. 53:855-863), and that it is also Kane et al.'s own "
    "beam is not confirmed"
)
_JUDYN = (
    "michelg45/JuDyn.jl, src/input_functions/haug_rotation_profile.jl: angle "
    "omega T (tau^2/2 + (cos 2 pi tau - 1)/(2 pi)^2) for tau = t/T <= 1, omega T (tau - 1/2) "
    "after (the same profile, integrated)"
)

SPIN_UP_BEAM_KANE: dict[str, ReferenceValue] = {
    "length": ReferenceValue(10.0, "m", _AEROBEAMS, "code"),
    "bending_stiffness": ReferenceValue(1.4e4, "N m^2", _AEROBEAMS, "code"),
    "axial_stiffness": ReferenceValue(2.8e7, "N", _AEROBEAMS, "code"),
    "mass_per_length": ReferenceValue(1.2, "kg/m", _AEROBEAMS, "code"),
    "youngs_modulus": ReferenceValue(
        7.0e10, "Pa",
        "assumed decomposition consistent with " + _AEROBEAMS + ": E = 7e10, rho = 3000, "
        "A = 4e-4, I = 2e-7 reproduce EA, EI, rhoA and rhoI exactly; the usual statement "
        "of " + _KANE + " (not verified here)",
        "assumed",
    ),
    "density": ReferenceValue(3000.0, "kg/m^3", "assumed, see youngs_modulus", "assumed"),
    "area": ReferenceValue(4.0e-4, "m^2", "assumed, see youngs_modulus", "assumed"),
    "second_moment": ReferenceValue(2.0e-7, "m^4", "assumed, see youngs_modulus", "assumed"),
    "final_spin_rate": ReferenceValue(6.0, "rad/s", _AEROBEAMS + "; " + _JUDYN, "code"),
    "spin_up_time": ReferenceValue(15.0, "s", _AEROBEAMS + "; " + _JUDYN, "code"),
    "first_cantilever_frequency": ReferenceValue(
        3.7977, "rad/s",
        "derived: 1.875104^2 sqrt(EI/(rhoA L^4)) (0.6044 Hz), non-rotating",
        "derived",
    ),
    "linear_model_divergence_spin_rate": ReferenceValue(
        3.7977, "rad/s",
        "derived: without geometric stiffening the in-plane modal equation is "
        "q'' + (omega_1^2 - Omega^2) q = f, so the first mode loses stiffness once "
        "Omega > omega_1. Omega_s = 6 and 10 rad/s are above it (divergence expected; "
        "Kane et al.'s curves were not seen here); 4 rad/s is only just above",
        "derived",
    ),
    "southwell_coefficient_first_mode": ReferenceValue(
        1.1933, "-",
        "derived here: Rayleigh quotient of the centrifugal stiffness "
        "int rho A Omega^2 (L^2 - x^2)/2 phi'^2 dx / int rho A phi^2 dx with the first "
        "cantilever mode (no hub radius). With it the stiffened in-plane frequency is "
        "sqrt(omega_1^2 + (K - 1) Omega^2) = 4.62 rad/s at Omega = 6",
        "derived",
    ),
    "stiffened_in_plane_frequency_at_final_rate": ReferenceValue(
        4.6242, "rad/s", "derived: see southwell_coefficient_first_mode", "derived",
    ),
    "peak_angular_acceleration": ReferenceValue(
        0.8, "rad/s^2", "derived: 2 Omega_s/T at t = T/2 from the prescribed profile", "derived",
    ),
    "quasi_static_tip_deflection_bound": ReferenceValue(
        0.6286, "m",
        "derived, ORDER OF MAGNITUDE ONLY: static tip deflection 11 q0 L^4/(120 EI) of a "
        "non-rotating cantilever under the linearly varying inertial load rhoA x "
        "Omega_dot_max (q0 = 9.6 N/m). Dynamics and centrifugal stiffening change it; "
        "it only says the lag deflection during spin-up is tenths of a metre, not mm",
        "derived",
    ),
    "steady_axial_tip_stretch_at_final_rate": ReferenceValue(
        5.143e-4, "m",
        "derived: rhoA Omega^2 L^3/(3 EA) for a uniform bar spinning about its root",
        "derived",
    ),
}

# ---------------------------------------------------------------------------------------
# 4. Euler-Bernoulli beam eigenvalues and the torque-free rigid body
# ---------------------------------------------------------------------------------------

_BLEVINS = (
    "Blevins, R.D., Formulas for Natural Frequency and Mode Shape (Van Nostrand "
    "Reinhold 1979; Krieger reprint 2001), chapter on straight beams, table of "
    "single-span beam frequencies (Table 8-1); also Meirovitch, Elements of Vibration "
    "Analysis (bending vibration of beams). Re-computed here as roots of the frequency "
    "equation (scipy brentq) to 10 digits"
)

_CLAMPED_FREE = _BLEVINS + "; roots of 1 + cos x cosh x = 0"
_PINNED_FREE = _BLEVINS + "; roots of tan x = tanh x"
_FREE_FREE = _BLEVINS + "; elastic roots of cos x cosh x = 1"

BEAM_EIGENVALUES_BETA_L: dict[str, ReferenceValue] = {
    "clamped_free_1": ReferenceValue(1.875104069, "-", _CLAMPED_FREE, "published"),
    "clamped_free_2": ReferenceValue(4.694091133, "-", _CLAMPED_FREE, "published"),
    "clamped_free_3": ReferenceValue(7.854757438, "-", _CLAMPED_FREE, "published"),
    "clamped_free_4": ReferenceValue(10.99554073, "-", _CLAMPED_FREE, "published"),
    "pinned_free_1": ReferenceValue(3.926602312, "-", _PINNED_FREE, "published"),
    "pinned_free_2": ReferenceValue(7.068582746, "-", _PINNED_FREE, "published"),
    "free_free_1": ReferenceValue(4.730040745, "-", _FREE_FREE, "published"),
    "free_free_2": ReferenceValue(7.853204624, "-", _FREE_FREE, "published"),
}
"""omega_n = (beta_n L)^2 sqrt(EI / (rho A L^4)) for a uniform Euler-Bernoulli beam."""

TORQUE_FREE_RIGID_BODY: dict[str, str] = {
    "equations": (
        "Euler's equations J omega_dot + omega x (J omega) = M, M = 0 (Singh et al. 2019, "
        "Eqs. 25-26; any rigid-body dynamics text, e.g. Goldstein, Classical Mechanics, "
        "chapter on rigid-body equations of motion; Wie, Space Vehicle Dynamics and "
        "Control)"
    ),
    "invariants": (
        "With M = 0: the angular momentum vector R J omega is constant in the inertial "
        "frame, and T = omega.J omega / 2 and |J omega| are constant in the body frame"
    ),
    "stability": (
        "Spin about the axes of largest and smallest principal inertia is stable, about "
        "the intermediate axis unstable (Euler/Poinsot; intermediate-axis theorem)"
    ),
}

# ---------------------------------------------------------------------------------------
# 5. Solar-array frequencies: sanity range only
# ---------------------------------------------------------------------------------------

SOLAR_ARRAY_FREQUENCIES: dict[str, ReferenceValue] = {
    "apple_deployed_out_of_plane_bending": ReferenceValue(
        1.54, "Hz",
        "Space Solar Power Review vol. 7 nos. 3-4 (1988), paper on the APPLE and IRS "
        "solar array mechanisms (ssi.org archive): APPLE deployed array, bending out of "
        "plane (in plane 3.20 Hz, torsion 5.74 Hz). Not Envisat; for scale only",
        "published",
    ),
    "irs_deployed_out_of_plane_bending": ReferenceValue(
        0.39, "Hz",
        "same source: IRS (1000 kg LEO satellite, 6-panel arrays) deployed array, "
        "bending out of plane (in plane 1.07 Hz, torsion 3.3 Hz). Not Envisat",
        "published",
    ),
    "cts_array_mode_band_low": ReferenceValue(
        0.1, "Hz",
        "Communications Technology Satellite flexible solar array tests: six major "
        "modes observed between 0.1 and 1.0 Hz, damping 0.001-0.01 (abstract, "
        "'Functional and dynamics testing of the flexible solar array for the CTS')",
        "published",
    ),
    "cts_array_mode_band_high": ReferenceValue(
        1.0, "Hz", "same source as cts_array_mode_band_low", "published",
    ),
}

PAPER_PANEL_MODEL: dict[str, ReferenceValue] = {
    # The paper's own beam models of the panels, clamped at the hub, 0.03 m x 0.03 m
    # section (I = 6.75e-8 m^4), density from panel mass / beam volume.
    "chaser_panel_first_bending_E_1p71e11": ReferenceValue(
        2.435, "Hz",
        "derived: 1.8751^2 sqrt(EI/(m/L L^4)), L = 2.9 m, m = 25 kg, E = 1.71e11 "
        "(Singh et al. Table 1, case 1, the case the paper keeps)",
        "derived",
    ),
    "chaser_panel_first_bending_E_5p8e10": ReferenceValue(
        1.418, "Hz", "derived: same with E = 5.8e10 (the paper's 1 m element value)", "derived",
    ),
    "envisat_panel_first_bending_E_1p71e11": ReferenceValue(
        0.0611, "Hz", "derived: L = 14.2 m, m = 338 kg, E = 1.71e11", "derived",
    ),
    "envisat_panel_first_bending_E_5p8e10": ReferenceValue(
        0.0356, "Hz", "derived: L = 14.2 m, m = 338 kg, E = 5.8e10", "derived",
    ),
}

NOT_FOUND: tuple[str, ...] = (
    "Jonker (1988) / Jonker & Meijaard (1990) slider-crank: published midpoint deflection "
    "peaks, the crank angles at which they occur, and the initial conditions of the "
    "published curve (no table or digitised figure found)",
    "Ellenbroek & Schilder (2018) version of the slider-crank (their exact data and curves)",
    "Cardona (2000) spherical beam: initial orientation of the beam, the duration of the "
    "100 N tip impulse, and any value read from the published angular-velocity curve",
    "Kane, Ryan & Banerjee (1987): their own beam data and the tip-deflection peak and "
    "final values from their figures. AeroBeams stores a self-generated inertial tip "
    "trajectory (test/newTestDataGenerators/spinupRobotArm/u1_tip.txt, u2_tip.txt at "
    "commit 04634043); post-processed here it keeps |r_tip| = L to 1e-5 but lags the "
    "prescribed angle by 0.27 rad at t = 20 s (its root uses a pin in a rotating basis, "
    "not a clamp), so it is not a usable reference for a clamped spin-up beam",
    "Envisat solar array or e.deorbit chaser panel first bending frequency: no public value "
    "found; use SOLAR_ARRAY_FREQUENCIES only as an order-of-magnitude range",
)

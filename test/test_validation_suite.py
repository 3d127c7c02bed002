"""The validation suite's truths as tests (quick variants of `ffr-sim validate`).

Each case compares the engine with an independent reference (beam theory, conservation laws,
rigid-body kinematics, Euler-Bernoulli panel frequencies, Eqs. 18/20); the tolerance and its reason
are in each CaseResult's note (src/ffr/validation/cases.py).
"""
from __future__ import annotations

import pytest

from ffr.validation import cases

CASES = [cases.beam_frequencies, cases.beam_statics, cases.rigid_invariance,
         cases.rigid_body_conservation, cases.flexible_spin_conservation, cases.slider_crank,
         cases.spherical_beam, cases.spin_up_beam, cases.satellites, cases.bdf_cross_check]


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.__name__)
def test_validation_case(case):
    results = case(None, True)
    assert results, "a case must check something"
    failed = [f"{r.quantity}: {r.value:.6g} vs {r.reference:.6g} (error {r.error:.3g} > {r.tolerance:.3g}) {r.note}"
              for r in results if not r.passed]
    assert not failed, "\n".join(failed)


def test_spin_up_without_stiffening_really_diverges():
    """The negative control: one linear superelement (frame at the root) blows up at 6 rad/s."""
    rec, diverged = cases._spin_up("single", 10, 1e-3, 20.0)
    assert diverged


def test_lumped_inertia_option_differs_measurably():
    """Paper-faithful lumped inertia vs consistent: same rigid inertia (round-off: measured <= 1 eps,
    bound 100 eps), different first frequency: lumped 5.3 % lower at 3 panel elements (1.355 against
    1.431 Hz); band 2 % to 10 %."""
    import numpy as np

    from ffr.models.satellites import build, chaser_spec
    from ffr.engine.simulation import Simulation, linearised_frequencies_hz

    f = {}
    for option in ("consistent", "lumped"):
        sat = build(chaser_spec(elements=3, inertia=option))
        assert np.allclose(sat.report["model_inertia_kg_m2"], [1521.0, 1322.0, 560.0], rtol=100 * np.finfo(float).eps,
                           atol=0)
        f[option] = linearised_frequencies_hz(Simulation(sat.system.compile()), drop_below_hz=1e-6)[0]
    # lumped masses under-represent the bending mode's inertia distribution: lower frequency
    assert f["lumped"] < f["consistent"]
    assert 0.02 < (f["consistent"] - f["lumped"]) / f["consistent"] < 0.1

"""The compliant flypast reads its contact laws from the one table (clearance_env.contact_laws) and refuses a law
it has no dimensionless form for, instead of running it through another law's branch."""

from __future__ import annotations

import math

import numpy as np
import pytest

from clearance_env.contact import ContactParams, ResolvedContact, contact_force
from clearance_env.contact_laws import CONTACT_LAWS, ContactLaw
from clearance_env.haines import compliant
from clearance_env.haines.compliant import SUPPORTED_LAWS, CompliantContact, contact_groups
from clearance_env.haines.compliant_chart import place_on_compliant_chart


@pytest.mark.parametrize("law", SUPPORTED_LAWS)
def test_the_dimensionless_kernel_force_is_the_table_law_scaled(law: str) -> None:
    """_force(z, z') = F_c(e z, (e/T) z') / F0 for each supported law, with k = Pi^2 F0 / e (K = Pi^2 F0 / e^n)
    and c = 2 zeta Pi F0 T / e: the kernel's law ids select the same law as the dimensional table."""
    e, f0, t = 1e-4, 250.0, 3e-4
    pi, zeta, n, cr, vimp = 7.0, 0.3, 1.5, 0.8, 0.4
    ct = CompliantContact(pi=pi, zeta=zeta, law=law, exponent=n, restitution=cr)
    spec = CONTACT_LAWS[law]
    stiffness = pi * pi * f0 / e**ct.exponent_used
    damping = 2.0 * zeta * pi * f0 * t / e if spec.damping_from_ratio else 0.0
    cp = ContactParams(spec.law_id, stiffness, damping, cr, n, e, 0.0, 1e-3, 0.0)
    rng = np.random.default_rng(3)
    for z in rng.normal(size=(5, 4)) * np.array([0.3, 0.3, 2.0, 2.0]) + np.array([1.0, 0.2, 0.0, 0.0]):
        f1, f2, _ = compliant._force(
            z[0], z[1], z[2], z[3], ct.law_id, pi, zeta, ct.exponent_used, ct.beta, vimp
        )
        fx, fy, _, _ = contact_force(
            e * z[0], e * z[1], e / t * z[2], e / t * z[3], cp, vimp * e / t, True, 0.0
        )
        assert f1 == pytest.approx(fx / f0, rel=1e-12, abs=1e-12)
        assert f2 == pytest.approx(fy / f0, rel=1e-12, abs=1e-12)


def test_an_id_outside_the_supported_laws_gives_no_force_of_another_law() -> None:
    assert max(CONTACT_LAWS[name].law_id for name in SUPPORTED_LAWS) == 2
    out = compliant._force(1.01, 0.0, 0.5, 0.0, 3, 5.0, 0.1, 1.5, 0.2, 1.0)
    assert all(math.isnan(v) for v in out)


@pytest.fixture
def new_law(monkeypatch: pytest.MonkeyPatch) -> str:
    """A law added to the contact table (as a new law would be) that the compliant flypast has no form for."""
    law = ContactLaw(
        "hunt-crossley", 3, "Hunt-Crossley", False, False, 1e11, "N/m^n", False, lambda k, n, f: k
    )
    monkeypatch.setitem(CONTACT_LAWS, law.name, law)
    return law.name


def test_a_new_table_law_is_refused_by_the_compliant_contact(new_law: str) -> None:
    with pytest.raises(
        ValueError, match=r"CompliantContact.law = 'hunt-crossley': the compliant flypast has no"
    ):
        CompliantContact(pi=10.0, law=new_law)
    with pytest.raises(ValueError, match=r"CompliantContact.law = 'nope' is not a known contact law"):
        CompliantContact(pi=10.0, law="nope")


def test_a_new_table_law_is_refused_by_the_groups_and_the_chart(new_law: str) -> None:
    class _Flypast:
        h1, h2, h3, M0, force_scale, time_scale, crank_angle_deg = 1.5, 60.0, 0.5, 0.2, 30.0, 1e-3, 90.0

    contact = ResolvedContact(new_law, 1e11, 0.0, 0.9, 1.5, 1e-4)
    with pytest.raises(
        ValueError, match=r"contact.law = 'hunt-crossley'.*supported: \('kv', 'kv-eq32', 'ln'\)"
    ):
        contact_groups(_Flypast(), contact)
    with pytest.raises(ValueError, match=r"contact.law = 'hunt-crossley'"):
        place_on_compliant_chart(_Flypast(), contact)


def test_the_direct_flypast_refuses_a_law_it_does_not_write() -> None:
    from clearance_env.haines.direct_flypast import mechanism_flypast_loss
    from clearance_env.params import preset

    sc = preset().with_contact(law="ln")
    with pytest.raises(ValueError, match=r"law = 'ln'.*written for law 'kv' without friction"):
        mechanism_flypast_loss(sc, 1.0, 1e-3, 0.2)
    with pytest.raises(ValueError, match=r"time_scale = -1.0 must be finite and > 0"):
        mechanism_flypast_loss(preset(), 1.0, -1.0, 0.2)

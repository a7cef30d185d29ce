"""Slider-crank regression values of the rigid simulator, recorded before its kernel took the mechanism as data.

The values below were printed by the code of commit 6af1841 (whose ``clearance_env/rigid.py`` is that of 7d9cff1,
the last change to the rigid kernel before the mechanism dispatcher): every field of these runs, and of others, was
compared byte for byte between that code and the dispatcher's kind 1 (identical). The kernel is scalar IEEE
arithmetic (no BLAS, no fused multiply-add), so the same values come out on any CPU with the same ``libm``; the
floats are compared to 1e-12 relative and the step counts exactly.
"""

from __future__ import annotations

import numpy as np
import pytest

from clearance_env import preset
from clearance_env.haines.flypast_simulation import quasi_static_state
from clearance_env.params import Scenario
from clearance_env.rigid import simulate_rigid, simulate_rigid_batch, simulate_rigid_window, subsystem_energy

REL = 1e-12


def _scenario(name: str) -> Scenario:
    paper = preset("paper")
    return {
        "original": paper,
        "friction": paper.with_contact(friction=0.1, friction_velocity=1e-3).with_pin_radius(0.01),
        "ln": paper.with_contact(law="ln", stiffness=None),
        "w150": paper.with_omega(150.0).with_clearance(3e-4),
    }[name]


_KW = {
    "original": {},
    "friction": dict(revolutions=2.0, transient_revolutions=0.0),
    "ln": {},
    "w150": dict(samples_per_revolution=360),
}

# name: (nsteps, nfev, nrejected, loss/rev, free-flight fraction, max force, first loss angle,
#        samples (n//3, n//2, n-1) of contact_force, driving_torque, slider_force, subsystem_energy, final work)
RECORDED = {
    "original": (
        13028,
        78684,
        78,
        5.0,
        0.013745919556369715,
        645.5534648549896,
        308.92868374659474,
        [
            [89.37467385911333, -62.047576128574974],
            [-469.79087684427896, -164.93121083129265],
            [-469.791282212197, -164.93177161626232],
        ],
        [-2.365224447585332, -8.411491752395895, -8.411520352429315],
        [-35.197767476106534, 117.29186060469637, 117.29179118123405],
        [7.337175378344766, 2.240574251309658, 2.2405739854217446],
        0.0549705201045457,
    ),
    "friction": (
        6953,
        43082,
        218,
        13.499999999999996,
        0.05503473752941132,
        2447.857323243004,
        3.950523498986553,
        [
            [270.7697766043266, 239.85852105457303],
            [-385.1012331936713, -186.09297998204812],
            [-386.80416956021776, -188.04861345742313],
        ],
        [6.202710701822048, -9.065157402830753, -9.162521155777258],
        [-155.65354031453177, 73.4741292383165, 73.30535569384843],
        [3.341676858015309, 2.237445998290375, 2.234950028898435],
        3.606157009519857,
    ),
    "ln": (
        16349,
        99874,
        286,
        5.0,
        0.01776275601916249,
        1254.8529795487013,
        308.691941523201,
        [
            [87.11126712168917, -63.59749891662747],
            [-491.664845844298, -150.45985213603467],
            [-474.60119835804954, -116.36245210900981],
        ],
        [-2.225732862070978, -7.673452458937736, -5.934485057559438],
        [-35.855750180073414, 131.0852994536709, 138.06892039948045],
        [7.345515093201528, 2.2435059038898215, 2.2518756898866887],
        0.06505774898951719,
    ),
    "w150": (
        9982,
        60490,
        82,
        11.000000000000002,
        0.0933589692848115,
        4549.964116717479,
        107.88140051827413,
        [
            [297.3330191936234, -219.3203829328477],
            [-1189.6124593128422, -450.61330115554017],
            [-390.9680749932123, -165.7985250143686],
        ],
        [-7.539725583498201, -22.981278358932684, -8.45572477573289],
        [-123.54434672885716, 281.78108990473487, 96.3275383547249],
        [16.342788533409152, 5.055053095748634, 4.963457040983035],
        1.049574281579784,
    ),
}


def _check(sc: Scenario, r, recorded) -> None:  # type: ignore[no-untyped-def]
    nsteps, nfev, nrej, loss, free, fmax, angle, force, torque, slider, energy, work = recorded
    assert (r.nsteps, r.nfev, r.nrejected) == (nsteps, nfev, nrej)
    st = r.statistics
    assert st.loss_events_per_rev == pytest.approx(loss, rel=REL)
    assert st.free_flight_fraction == pytest.approx(free, rel=REL)
    assert st.max_contact_force == pytest.approx(fmax, rel=REL)
    assert st.loss_crank_angles_deg[0] == pytest.approx(angle, rel=REL)
    n = r.t.size
    idx = [n // 3, n // 2, n - 1]
    np.testing.assert_allclose(r.contact_force[idx], force, rtol=REL)
    np.testing.assert_allclose(r.driving_torque[idx], torque, rtol=REL)
    np.testing.assert_allclose(r.slider_force[idx], slider, rtol=REL)
    np.testing.assert_allclose(subsystem_energy(sc, r)[idx], energy, rtol=REL)
    assert r.extras["work_by_crank"][-1] == pytest.approx(work, rel=REL)


@pytest.mark.parametrize("name", list(RECORDED))
def test_slider_crank_runs_keep_their_recorded_numbers(name: str) -> None:
    sc = _scenario(name)
    r = simulate_rigid(sc, **_KW[name])
    assert r.mechanism == "slider-crank" and r.joint == "A"
    _check(sc, r, RECORDED[name])


def test_window_from_quasi_static_contact_keeps_its_recorded_numbers() -> None:
    sc = preset("paper")
    period = 2 * np.pi / sc.omega
    t0 = 0.4 * period
    r = simulate_rigid_window(sc, t0, t0 + 0.7 * period, quasi_static_state(sc, t0))
    _check(
        sc,
        r,
        (
            1506,
            9131,
            14,
            7.142857142857143,
            0.019572927872912114,
            641.8134332874723,
            308.8466592976905,
            [
                [299.09223248171867, 211.58581838146674],
                [236.45006906776115, 248.2992077247009],
                [-381.18991805059636, -59.95681380409217],
            ],
            [4.115205195895995, 12.058953522455816, 8.953138273688223],
            [-146.93434446139145, -161.35668378578038, 31.925088728783344],
            [2.1668610658034013, 8.872907261093872, 3.2085706112423416],
            -1.7809427073855404,
        ),
    )


def test_batch_keeps_the_recorded_statistics() -> None:
    (ln,) = simulate_rigid_batch([_scenario("ln")])
    nsteps, nfev, _nrej, loss, free, fmax, angle = RECORDED["ln"][:7]
    assert (ln.nsteps, ln.nfev) == (nsteps, nfev)
    assert ln.statistics.loss_events_per_rev == pytest.approx(loss, rel=REL)
    assert ln.statistics.free_flight_fraction == pytest.approx(free, rel=REL)
    assert ln.statistics.max_contact_force == pytest.approx(fmax, rel=REL)
    assert ln.statistics.loss_crank_angles_deg[0] == pytest.approx(angle, rel=REL)

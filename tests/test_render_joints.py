"""The contact-force figure at any clearance joint: its nominal curve is the joint's nominal reaction (at A the
closed-form bearing force, at B the coupler's Newton equation with A's force), its flypasts those of clearance at
that joint alone, and ``clearance-env simulate --clearance-joints A,B --plot`` draws every joint, the worst first.

References: :func:`clearance_env.nominal.bearing_force` (seed eq. 1, closed form) at A; Newton's second law on the
coupler, ``F_A - F_B = m_c a_c`` (``F_A`` on the coupler from the crank, ``F_B`` on the slider from the coupler,
``a_c`` the coupler's centre-of-mass acceleration of the general nominal analysis), at B.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from clearance_env import render
from clearance_env.haines.hparams import haines_parameters
from clearance_env.mechanism.analysis import nominal_solution
from clearance_env.nominal import bearing_force
from clearance_env.params import REFERENCE_DESIGNS, preset
from clearance_env.rigid import simulate_rigid
from tests.test_hardening import cli

MARGIN_14 = REFERENCE_DESIGNS["margin-1.4"]
TH = np.linspace(0.0, 2 * np.pi, 181)


def _scenario():  # type: ignore[no-untyped-def]
    return replace(preset("paper"), counterweight=MARGIN_14)


def test_nominal_curve_at_a_is_the_closed_form_bearing_force() -> None:
    sc = _scenario()
    np.testing.assert_allclose(
        render.nominal_joint_force(sc, "A", TH), bearing_force(sc, TH), rtol=1e-12, atol=1e-9
    )


def test_nominal_curve_at_b_balances_the_coupler_with_the_force_at_a() -> None:
    sc = _scenario()
    sol = nominal_solution(sc.mechanism, sc.omega, TH, sc.counterweights, method="general")
    c = sol.body_names.index("coupler")
    inertial = sol.body_mass[c] * sol.com_acceleration[:, c]  # m_c a_c [N]
    f_b = render.nominal_joint_force(sc, "B", TH)
    scale = np.abs(f_b).max()
    np.testing.assert_allclose(bearing_force(sc, TH) - f_b, inertial, rtol=0, atol=1e-9 * scale)
    assert not np.allclose(f_b, bearing_force(sc, TH), atol=1e-3 * scale)  # B's reaction is not A's


def _lines(fig, gid: str) -> list:  # type: ignore[no-untyped-def]
    return [ln for ax in fig.axes for ln in ax.get_lines() if ln.get_gid() == gid]


def test_cli_plot_with_several_joints_draws_each_joints_nominal_reaction_worst_first(
    capsys: pytest.CaptureFixture[str], tmp_path, monkeypatch
) -> None:  # type: ignore[no-untyped-def]
    pytest.importorskip("matplotlib")
    drawn: list[dict[str, object]] = []
    save = render._save

    def capture(fig, path, fmt=None):  # type: ignore[no-untyped-def]
        drawn.append(
            {
                "nominal": {g: _lines(fig, f"nominal {g}") for g in ("A", "B")},
                "flypasts": {g: len(_lines(fig, f"flypast {g}")) for g in ("A", "B")},
                "ylabels": [ax.get_ylabel() for ax in fig.axes],
                "titles": [ax.get_title() for ax in fig.axes],
            }
        )
        return save(fig, path, fmt)

    monkeypatch.setattr(render, "_save", capture)
    m = MARGIN_14
    path = tmp_path / "ab.png"
    args = ("--design", f"{m.mass},{m.a},{m.b}", "--revolutions", "2", "--samples-per-revolution", "360")
    code, _, err = cli(
        capsys,
        "simulate",
        "--clearance-joints",
        "A,B",
        *args,
        "--no-convergence-check",
        "--quiet",
        "--plot",
        str(path),
    )
    assert code == 0, err
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    sc = replace(_scenario(), extra_joints=(replace(_scenario().joint, name="B"),))
    worst = simulate_rigid(sc, revolutions=2.0, samples_per_revolution=360).joint
    (fig,) = drawn
    assert fig["ylabels"][0] == f"contact force at {worst} [N]"  # the worst joint's row first
    # each locus on the joint's second body: at A the coupler (from the crank), at B the slider (from the coupler)
    assert {
        "force locus at A on the coupler (flypasts circled)",
        "force locus at B on the slider (flypasts circled)",
    } <= set(fig["titles"])  # type: ignore[arg-type]
    for name in ("A", "B"):
        (line,) = fig["nominal"][name]  # type: ignore[index]
        th = np.radians(line.get_xdata())
        np.testing.assert_allclose(
            line.get_ydata(), np.linalg.norm(render.nominal_joint_force(sc, name, th), axis=1), rtol=1e-12
        )
        assert fig["flypasts"][name] == len(haines_parameters(sc.only_joint(name)).flypasts)  # type: ignore[index]
    # the two curves differ: each row draws its own joint's reaction
    a, b = (fig["nominal"][g][0].get_ydata() for g in ("A", "B"))  # type: ignore[index]
    assert np.max(np.abs(a - b)) > 1e-2 * np.max(a)

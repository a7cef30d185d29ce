"""Clearance at several joints as a scenario: ``Scenario.extra_joints``, the rigid simulator on it, the mechanism
file's ``[clearance] joints`` and per-joint tables, the CLI's ``--clearance-joints``, the design constraint and the
environment's reward at every clearance joint.

References: the multi-joint kernel itself (:func:`clearance_env.rigid_multi.simulate_rigid_multi`, tested in
tests/test_rigid_multi.py), and the single-joint simulator for one joint. The physical case is the seed's
margin-1.4 design (Table 2) at 100 rad/s, k = 1e8 N/m, 50 um: it keeps contact with clearance at A alone and
loses it about twice a revolution at A and at B when B has the same clearance (results/two_joint_slider_crank.md).
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from clearance_env.design import CounterweightProblem
from clearance_env.params import REFERENCE_DESIGNS, ClearanceJoint, FourBar, Scenario, preset
from clearance_env.rigid import simulate_rigid, simulate_rigid_batch
from clearance_env.rigid_multi import simulate_rigid_multi
from clearance_env.robust.config import parse_study
from clearance_env.robust.envelope import OperatingEnvelope, evaluate_point
from tests.test_hardening import cli

REVS = 3.0
MARGIN_14 = REFERENCE_DESIGNS["margin-1.4"]


def _seed_design(joints: tuple[str, ...] = ("A",)) -> Scenario:
    sc = replace(preset("paper"), counterweight=MARGIN_14)
    extra = tuple(replace(sc.joint, name=n) for n in joints[1:])
    return replace(sc, joint=replace(sc.joint, name=joints[0]), extra_joints=extra)


# -- Scenario ------------------------------------------------------------------------------------------------


def test_clearance_joints_lists_joint_then_extra_joints() -> None:
    sc = _seed_design(("A", "B"))
    assert sc.clearance_joint_names == ("A", "B")
    assert sc.clearance_joints[0] is sc.joint
    assert sc.only_joint("B").joint.name == "B" and sc.only_joint("B").extra_joints == ()
    assert preset("paper").clearance_joints == (preset("paper").joint,)


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        ((ClearanceJoint(name="A"),), ("extra_joints[0].name", "'A'", "repeats", "('O2', 'A', 'B')")),
        ((ClearanceJoint(name="B"), ClearanceJoint(name="B")), ("extra_joints[1].name", "'B'", "repeats")),
        (
            (ClearanceJoint(name="O4"),),
            ("extra_joints[0].name", "'O4'", "not a revolute joint", "('O2', 'A', 'B')"),
        ),
        (("B",), ("Scenario.extra_joints", "'B'", "tuple of ClearanceJoint")),
    ],
)
def test_extra_joints_are_validated_with_the_field_value_and_allowed_names(extra, words) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ValueError) as exc:
        Scenario(extra_joints=extra)
    for w in words:
        assert w in str(exc.value)


def test_four_bar_takes_clearance_at_all_four_joints() -> None:
    sc = Scenario(
        mechanism=FourBar(),
        joint=ClearanceJoint(name="O2"),
        extra_joints=tuple(ClearanceJoint(name=n) for n in ("A", "B", "O4")),
    )
    assert sc.clearance_joint_names == ("O2", "A", "B", "O4")


# -- the rigid simulator ---------------------------------------------------------------------------------------


def test_simulate_rigid_with_extra_joints_is_the_multi_joint_kernel_exactly() -> None:
    sc = _seed_design(("A", "B"))
    res = simulate_rigid(sc, revolutions=REVS)
    ref = simulate_rigid_multi(replace(sc, extra_joints=()), sc.clearance_joints, revolutions=REVS)
    assert res.joint_statistics == ref.joints
    assert res.statistics == ref.statistics and res.joint == ref.worst_joint
    # the case of the module docstring: both joints lose contact, the worst has the most losses
    assert all(st.loss_events_per_rev > 0 for st in res.joint_statistics.values())
    worst = max(st.loss_events_per_rev for st in res.joint_statistics.values())
    assert res.statistics.loss_events_per_rev == worst
    # the histories are the worst joint's (tests/test_rigid_multi_histories.py); the slider's guide force balances
    # B's force on the slider, N = -F_By
    np.testing.assert_array_equal(res.normal_force, ref.joint_forces[ref.worst_joint][:, 2])
    np.testing.assert_array_equal(res.slider_force, -ref.joint_forces["B"][:, 1])
    # with B ideal its constraint force is not sampled: reading the guide force says so instead of returning
    # wrong arrays
    no_b = simulate_rigid(_seed_design(("A", "O2")), revolutions=REVS)
    with pytest.raises(ValueError, match="several joints"):
        _ = no_b.slider_force
    assert "<not recorded>" in repr(no_b)
    # the batched runs give the same statistics
    summary = simulate_rigid_batch([sc, sc.only_joint("A")], revolutions=REVS, threads=1)
    assert summary[0].statistics == res.statistics and summary[0].joint_statistics == res.joint_statistics
    assert summary[1].joint_statistics == {"A": summary[1].statistics}


def test_without_extra_joints_simulate_rigid_is_unchanged_bit_for_bit() -> None:
    sc = _seed_design(("A",))
    res = simulate_rigid(sc, revolutions=REVS)
    ref = simulate_rigid_multi(sc, (sc.joint,), revolutions=REVS)  # k = 1: the single-joint simulator
    assert res.joint_statistics == {"A": res.statistics} == ref.joints
    assert res.normal_force.shape == res.t.shape  # histories as before
    # the margin-1.4 design keeps contact at A alone (results/two_joint_slider_crank.md: 0 losses)
    assert res.statistics.loss_events_per_rev == 0.0


def test_flexible_simulate_hands_several_joints_to_the_multi_joint_model() -> None:
    from clearance_env.flexible import simulate_flexible
    from clearance_env.flexible_multi import simulate_flexible_multi

    sc = _seed_design(("A", "B"))
    res = simulate_flexible(sc, revolutions=2.0)
    ref = simulate_flexible_multi(sc.only_joint("A"), sc.clearance_joints, revolutions=2.0)
    assert res.joint_statistics == ref.joints and res.joint == ref.worst_joint
    np.testing.assert_array_equal(res.normal_force, ref.joint_forces[ref.worst_joint][:, 2])
    with pytest.raises(ValueError, match=r"event_times.*keeps each joint's statistics"):
        _ = res.event_times
    with pytest.raises(ValueError, match=r"initial_state.*must be None"):
        simulate_flexible(sc, revolutions=2.0, initial_state=object())  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"\('A', 'O2'\).*\('A', 'B'\)"):
        simulate_flexible(_seed_design(("A", "O2")), revolutions=2.0)


# -- the mechanism file ------------------------------------------------------------------------------------------

FOUR_BAR = """
[mechanism]
type = "four-bar"
crank_length = 0.051
coupler_length = 0.152
rocker_length = 0.127
ground_length = 0.140
crank_mass = 0.114
coupler_mass = 0.341
rocker_mass = 0.285

[clearance]
joints = ["A", "B"]
radius = [5e-5, 3e-4]
stiffness = [5e7, 2e8]
friction = 0.1
pin_radius = 0.005
"""


def test_file_defaults_and_per_joint_overrides_land_in_each_joint() -> None:
    study = parse_study(FOUR_BAR + "\n[clearance.B]\nradius = 1e-7\nstiffness = 1e11\ncontact = 'kv'\n")
    sc = study.scenario
    a, b = sc.clearance_joints
    assert (a.name, b.name) == ("A", "B")
    centre = study.envelope.centre
    assert a.clearance == pytest.approx(centre.clearance) and a.contact.stiffness == pytest.approx(
        centre.stiffness
    )
    assert (b.clearance, b.contact.stiffness) == (1e-7, 1e11)
    assert a.contact.friction == b.contact.friction == 0.1 and a.pin_radius == b.pin_radius == 0.005
    # over the envelope, A follows the ranges, B keeps its own radius and stiffness
    assert dict(study.envelope.fixed) == {"B": ("clearance", "law", "stiffness")}
    for point in ((80.0, 5e-5, 5e7), (150.0, 3e-4, 2e8)):
        from clearance_env.robust.envelope import EnvelopePoint

        at = study.envelope.scenario_at(sc, EnvelopePoint(*point))
        assert (at.joint.clearance, at.joint.contact.stiffness) == point[1:]
        assert (at.extra_joints[0].clearance, at.extra_joints[0].contact.stiffness) == (1e-7, 1e11)
    assert study.verification_model == "rigid"


@pytest.mark.parametrize(
    ("extra", "words"),
    [
        ("\n[clearance.B]\nwear = 1\n", ("[clearance.B] wear", "unknown key", "radius")),
        ("\n[clearance.O4]\nradius = 1e-5\n", ("[clearance.O4]", "not a clearance joint", "A, B")),
        ("\n[clearance.B]\nradius = [1e-5, 2e-5]\n", ("[clearance.B] radius", "a number")),
        ("\n[clearance.B]\nradius = 0.5\n", ("[clearance.B] radius", "0.5", "[1e-07, 0.01]")),
    ],
)
def test_file_refuses_bad_per_joint_tables(extra: str, words: tuple[str, ...]) -> None:
    with pytest.raises(ValueError) as exc:
        parse_study(FOUR_BAR + extra)
    for w in words:
        assert w in str(exc.value)


@pytest.mark.parametrize(
    ("old", "new", "words"),
    [
        ('joints = ["A", "B"]', 'joints = ["A", "B"]\njoint = "A"', ("[clearance] joints", "not both")),
        ('joints = ["A", "B"]', 'joints = ["A", "C"]', ("[clearance] joints", "'C'", "O2, A, B, O4")),
        ('joints = ["A", "B"]', 'joints = ["A", "A"]', ("[clearance] joints", "twice")),
    ],
)
def test_file_refuses_bad_joint_lists(old: str, new: str, words: tuple[str, ...]) -> None:
    with pytest.raises(ValueError) as exc:
        parse_study(FOUR_BAR.replace(old, new))
    for w in words:
        assert w in str(exc.value)


def test_slider_crank_file_with_three_joints_needs_the_rigid_verification() -> None:
    text = '[clearance]\njoints = ["A", "B", "O2"]\n'
    assert parse_study(text + "[verification]\nmodel = 'rigid'\n").scenario.clearance_joint_names == (
        "A",
        "B",
        "O2",
    )
    with pytest.raises(ValueError, match=r"\[verification\] model.*flexible"):
        parse_study(text + "[verification]\nmodel = 'flexible'\n")


# -- the command line -------------------------------------------------------------------------------------------


def test_cli_simulate_json_has_every_joint_and_the_worst_at_top_level(
    capsys: pytest.CaptureFixture[str],
) -> None:
    m = MARGIN_14
    code, out, _ = cli(
        capsys,
        "simulate",
        "--clearance-joints",
        "A,B",
        "--design",
        f"{m.mass},{m.a},{m.b}",
        "--revolutions",
        str(REVS),
        "--no-convergence-check",
        "--json",
        "--quiet",
    )
    assert code == 0
    data = json.loads(out)
    ref = simulate_rigid(_seed_design(("A", "B")), revolutions=REVS)
    assert set(data["joints"]) == {"A", "B"}
    for name, st in ref.joint_statistics.items():
        assert data["joints"][name]["loss_events_per_rev"] == st.loss_events_per_rev
        assert data["joints"][name]["contact_margin"] == st.contact_margin
    assert data["worst_joint"] == ref.joint
    assert data["loss_events_per_rev"] == data["joints"][ref.joint]["loss_events_per_rev"]
    assert data["contact_margin"] == min(v["contact_margin"] for v in data["joints"].values())


def test_cli_simulate_csv_with_several_joints_is_the_worst_joints_history(
    capsys: pytest.CaptureFixture[str], tmp_path
) -> None:  # type: ignore[no-untyped-def]
    m = MARGIN_14
    path = tmp_path / "ab.csv"
    args = ("--design", f"{m.mass},{m.a},{m.b}", "--revolutions", "2", "--samples-per-revolution", "360")
    code, _, _ = cli(
        capsys,
        "simulate",
        "--clearance-joints",
        "A,B",
        *args,
        "--no-convergence-check",
        "--quiet",
        "--csv",
        str(path),
    )
    assert code == 0
    rows = np.genfromtxt(path, delimiter=",", names=True)
    sc = replace(_seed_design(("A", "B")), counterweight=m)
    ref = simulate_rigid(sc, revolutions=2.0, samples_per_revolution=360)
    np.testing.assert_allclose(rows["Fn_N"], ref.normal_force, rtol=1e-8, atol=1e-9)
    np.testing.assert_array_equal(rows["in_contact"], ref.in_contact.astype(int))
    # clearance at B: the guide force balances B's force on the slider, N = -F_By
    np.testing.assert_allclose(
        rows["slider_force_N"], -ref.extras["joint_histories"]["B"]["force"][:, 1], rtol=1e-8, atol=1e-9
    )


def test_cli_refuses_extra_joints_where_the_model_has_none(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(capsys, "simulate", "--clearance-joints", "A,O2", "--model", "flexible", "--json")
    assert code == 2 and "--model rigid" in err and "A, O2" in err
    code, _, err = cli(capsys, "simulate", "--clearance-joints", "A,X", "--json")
    assert code == 2 and "'X'" in err and "('O2', 'A', 'B')" in err


# -- design against every joint ----------------------------------------------------------------------------------


def test_design_that_keeps_contact_at_a_alone_fails_at_the_second_joint() -> None:
    x = np.array([MARGIN_14.mass, MARGIN_14.a, MARGIN_14.b])
    alone = CounterweightProblem(_seed_design(("A",)), revolutions=REVS).evaluate(x)
    both = CounterweightProblem(_seed_design(("A", "B")), revolutions=REVS).evaluate(x)
    assert not alone.contact_lost and alone.joint == "A"
    assert both.contact_lost and set(both.joint_margins) == {"A", "B"}
    assert both.joint in ("A", "B") and both.joint_margins[both.joint] == min(both.joint_margins.values()) < 0
    # the envelope's point result names the joint as well
    sc = _seed_design(("A", "B"))
    env = OperatingEnvelope.around(sc)
    pt = evaluate_point(sc, env, x, env.centre, revolutions=REVS)
    assert pt.margin < 0 and pt.joint == both.joint and pt.joint_margins == both.joint_margins


def test_chart_fidelity_is_the_smallest_joint_chart_with_the_others_ideal() -> None:
    x = np.array([MARGIN_14.mass, MARGIN_14.a, MARGIN_14.b])
    sc = _seed_design(("A", "B"))
    both = CounterweightProblem(sc, fidelity="chart").evaluate(x)
    each = {n: CounterweightProblem(sc.only_joint(n), fidelity="chart").evaluate(x) for n in ("A", "B")}
    margins = {n: ev.chart["physical_margin"] for n, ev in each.items()}
    assert both.joint_margins == margins
    assert both.chart["physical_margin"] == min(margins.values())
    p = CounterweightProblem(sc)
    assert p.chart_margin(x, "physical", chart="rigid") == min(
        CounterweightProblem(sc.only_joint(n)).chart_margin(x, "physical", chart="rigid") for n in ("A", "B")
    )


# -- the environment --------------------------------------------------------------------------------------------


def test_env_reward_charges_the_losses_at_the_second_joint() -> None:
    from clearance_env.envs.slider_crank import SliderCrankClearanceEnv

    x = np.array([MARGIN_14.mass, MARGIN_14.a, MARGIN_14.b])
    out = {}
    for joints in (("A",), ("A", "B")):
        env = SliderCrankClearanceEnv(_seed_design(joints), revolutions=REVS)
        env.reset(seed=0)
        action = env.trials.problem.bounds.to_unit(x)
        _, reward, _, _, info = env.step(action)
        out[joints] = (reward, info)
    r1, i1 = out[("A",)]
    r2, i2 = out[("A", "B")]
    assert set(i1["joints"]) == {"A"} and set(i2["joints"]) == {"A", "B"}
    assert i1["reward_loss"] == 0.0
    losses = sum(v["loss_events_per_rev"] for v in i2["joints"].values())
    assert i2["joints"]["B"]["loss_events_per_rev"] > 0
    assert i2["reward_loss"] == pytest.approx(-losses)
    assert i2["contact_margin"] == min(v["contact_margin"] for v in i2["joints"].values())
    assert r2 < r1


def test_verification_names_the_failing_joint() -> None:
    from clearance_env.robust.verify import SteadyState, verify_design

    x = np.array([MARGIN_14.mass, MARGIN_14.a, MARGIN_14.b])
    sc = _seed_design(("A", "B"))
    problem = CounterweightProblem(sc)
    with pytest.warns(UserWarning, match="single point"):
        v = verify_design(
            problem,
            OperatingEnvelope.around(sc),
            x,
            fidelity="rigid",
            clearances=1,
            stiffnesses=1,
            neighbourhood=False,
            workers=1,
            criterion=SteadyState(revolutions=5, max_revolutions=5),
            stop_at_failure=True,
        )
    assert not v.passed
    failing = v.failing[0]
    assert failing.joint in ("A", "B") and set(failing.joint_margins) == {"A", "B"}
    assert failing.margin == min(failing.joint_margins.values()) < 0
    # the steady-state spread is checked at every joint on the sampled forces: contact is lost in every steady
    # revolution (about twice a revolution at each joint), so each per-revolution minimum is 0 and the point settled
    assert len(failing.per_revolution) == failing.revolutions == 5
    assert failing.converged and max(failing.per_revolution[-3:]) == 0.0


def test_env_from_a_mechanism_file_with_two_joints() -> None:
    from pathlib import Path

    from clearance_env.envs.slider_crank import SliderCrankClearanceEnv
    from clearance_env.robust.config import load_study

    path = Path(__file__).resolve().parents[1] / "examples" / "four_bar_two_joints.toml"
    sc = load_study(path).scenario
    assert sc.clearance_joint_names == ("A", "B")
    for fidelity in ("chart", "rigid"):
        env = SliderCrankClearanceEnv(sc, fidelity=fidelity, revolutions=REVS)
        env.reset(seed=0)
        _, _, _, _, info = env.step(np.zeros(3))
        assert info["failure"] == "" and set(info["joints"]) == {"A", "B"}
        if fidelity == "chart":  # each joint charted with the other ideal: the smallest margin decides
            margins = [v["physical_margin"] for v in info["joints"].values()]
            assert info["contact_margin"] == min(margins)
            assert info["reward_loss"] == -sum(m < 0 for m in margins)
        else:
            assert info["contact_margin"] == min(v["contact_margin"] for v in info["joints"].values())


def test_cli_design_verify_design_refuses_a_bad_design(capsys: pytest.CaptureFixture[str]) -> None:
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "examples" / "four_bar_two_joints.toml"
    code, _, err = cli(capsys, "design", "--config", str(path), "--verify-design", "-0.1,0,0", "--json")
    assert code == 2 and "--verify-design" in err and "-0.1" in err
    code, _, err = cli(capsys, "design", "--config", str(path), "--clearance-joints", "A,Q", "--json")
    assert code == 2 and "'Q'" in err and "O2" in err


def test_cli_hparams_judges_every_joint_with_the_others_ideal(capsys: pytest.CaptureFixture[str]) -> None:
    from clearance_env.haines.per_joint import joint_predictions

    code, out, _ = cli(
        capsys, "hparams", "--clearance-joints", "A,B", "--compliant-criterion", "none", "--json"
    )
    assert code == 0
    data = json.loads(out)
    sc = _seed_design(("A", "B"))
    sc = replace(sc, counterweight=preset("paper").counterweight, extra_joints=sc.extra_joints)
    pred = joint_predictions(sc.only_joint("A"), sc.clearance_joints, compliant=None)
    assert list(data["joints"]) == ["A", "B"] == data["clearance_joints"]
    for name, p in pred.items():
        got = data["joints"][name]
        assert got["joint"] == name and got["critical"] == p.analysis.critical
        assert [f["crank_angle_deg"] for f in got["flypasts"]] == [f.crank_angle_deg for f in p.flypasts]
    worst = min(pred, key=lambda n: pred[n].rigid_chart_margin)
    assert data["worst_joint"] == worst and data["critical"] == data["joints"][worst]["critical"]
    code, _, err = cli(capsys, "hparams", "--clearance-joints", "A,B", "--designs-file", "x.csv")
    assert code == 2 and "one clearance joint" in err

"""Options that do not apply, values out of range, files of the wrong kind: refused in one line naming the option
(or the file and line) and the valid range, never ignored or turned into a traceback; and the cases where the
right answer is to do the thing (a compliant chart plotted, a BOM or comments read)."""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import clearance_env  # noqa: F401  (registers the ids)
from clearance_env.cli import build_parser
from clearance_env.cli._common import contact_scenario
from clearance_env.designs_file import read_designs_table
from clearance_env.scan import read_designs_file
from tests.test_hardening import cli, one_line_status_2

ROOT = Path(__file__).resolve().parents[1]
SAC_POLICY = ROOT / "results" / "policies" / "sac_contextual.zip"


# -- contact-law options the law does not use --------------------------------------------------------


@pytest.mark.parametrize("command", ["simulate", "hparams"])
def test_damping_ratio_is_refused_for_a_law_without_one(
    capsys: pytest.CaptureFixture[str], command: str
) -> None:
    code, _, err = cli(capsys, command, "--contact", "ln", "--damping-ratio", "0.3")
    assert one_line_status_2(code, err)
    assert "--damping-ratio" in err and "--contact ln" in err and "kv, kv-eq32" in err


@pytest.mark.parametrize("law", ["kv", "kv-eq32"])
def test_damping_ratio_reaches_the_laws_that_have_one(law: str) -> None:
    args = build_parser().parse_args(["simulate", "--contact", law, "--damping-ratio", "0.3"])
    assert contact_scenario(args).joint.contact.damping_ratio == 0.3


# -- the designs file: one reader ----------------------------------------------------------------------

PLAIN = "m,a,b\n0,0,0\n0.1605,-0.1177,-0.0542\n"
DECORATED = "\ufeff# two designs\nm, a, b\n\n0,0,0\n   # the seed's design\n0.1605,-0.1177,-0.0542\n"


def test_bom_comments_and_blank_lines_read_alike_by_scan_and_hparams(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    plain, decorated = tmp_path / "plain.csv", tmp_path / "decorated.csv"
    plain.write_text(PLAIN, encoding="utf-8")
    decorated.write_text(DECORATED, encoding="utf-8")
    assert read_designs_file(decorated) == read_designs_file(plain)
    assert [r.line for r in read_designs_table(decorated)] == [4, 6]
    outs = []
    for path in (plain, decorated):
        code, out, err = cli(
            capsys, "hparams", "--designs-file", str(path), "--json", "--compliant-criterion", "none"
        )
        assert code == 0, err
        outs.append([json.loads(line) for line in out.splitlines()])
    assert outs[0] == outs[1] and len(outs[0]) == 2


@pytest.mark.parametrize("command", ["hparams", "scan"])
def test_a_file_that_is_not_utf8_is_named_with_its_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, command: str
) -> None:
    path = tmp_path / "latin1.csv"
    path.write_bytes("m,a,b\n0,0,0\n# poids caf\u00e9\n".encode("latin-1"))
    extra = ["--fidelity", "chart", "--out", str(tmp_path / "s.jsonl")] if command == "scan" else []
    code, _, err = cli(capsys, command, "--designs-file", str(path), *extra)
    assert one_line_status_2(code, err)
    assert str(path) in err and "line 3" in err and "UTF-8" in err and "0xe9" in err


def test_a_bom_before_a_bad_byte_counts_lines_from_the_file_start(tmp_path: Path) -> None:
    path = tmp_path / "d.csv"
    path.write_bytes(b"\xef\xbb\xbfm,a,b\n0,0,0\n0,\xff,0\n")
    with pytest.raises(ValueError, match=r"line 3: not UTF-8 text \(byte 0xff at column 3\)"):
        read_designs_table(path)


# -- chart subcommands -----------------------------------------------------------------------------------


@pytest.mark.parametrize("value", ["nan", "inf", "1"])
def test_chart_validity_names_revolutions(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, value: str
) -> None:
    code, _, err = cli(
        capsys, "chart", "validity", "--revolutions", value, "--designs", "2", "--out", str(tmp_path)
    )
    assert one_line_status_2(code, err) and f"--revolutions {value}" in err and "[2, 10000]" in err


def test_chart_plot_of_a_text_file_is_not_a_chart_and_suggests_no_unsafe_load(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    fake = tmp_path / "fake.npz"
    fake.write_text("not an archive\n")
    code, _, err = cli(capsys, "chart", "plot", str(tmp_path / "p.png"), "--chart", str(fake))
    assert one_line_status_2(code, err) and "not a chart file" in err and "pickle" not in err


def test_chart_plot_of_the_compliant_chart_asks_for_its_layer_then_draws_it(
    capsys: pytest.CaptureFixture[str], tmp_path: Path
) -> None:
    from clearance_env.haines.chart_data import load_chart
    from clearance_env.haines.compliant_chart import shipped_compliant_chart_path

    chart = shipped_compliant_chart_path()
    with pytest.raises(ValueError, match="is a compliant chart"):
        load_chart(chart)
    out = tmp_path / "layer.png"
    code, _, err = cli(capsys, "chart", "plot", str(out), "--chart", str(chart))
    assert one_line_status_2(code, err) and "compliant chart" in err and "--pi" in err and "--zeta" in err
    code, _, err = cli(
        capsys, "chart", "plot", str(out), "--chart", str(chart), "--pi", "30", "--zeta", "0.5"
    )
    assert one_line_status_2(code, err) and "--zeta 0.5" in err and "[0, 0.3]" in err
    code, _, err = cli(capsys, "chart", "plot", str(out), "--pi", "30")
    assert one_line_status_2(code, err) and "compliant chart" in err
    code, _, err = cli(
        capsys, "chart", "plot", str(out), "--chart", str(chart), "--pi", "30", "--zeta", "0.1"
    )
    assert code == 0, err
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


# -- a value that starts with '-' ----------------------------------------------------------------------------


def test_a_leading_minus_gets_the_equals_hint(capsys: pytest.CaptureFixture[str]) -> None:
    code, _, err = cli(capsys, "hparams", "--design", "-0.1,0,0")
    assert one_line_status_2(code, err) and "--design=-0.1,0,0" in err


def test_readme_hparams_examples_are_valid_designs(capsys: pytest.CaptureFixture[str]) -> None:
    text = (ROOT / "README.md").read_text()
    lines = [ln for ln in text.splitlines() if ln.startswith("clearance-env hparams")]
    assert len(lines) >= 2
    for line in lines:
        argv = line.split("#")[0].split()[1:]
        code, _, err = cli(capsys, *argv, "--compliant-criterion", "none")
        assert code == 0, (line, err)


# -- the compliant solver's Pi range, in the options the user typed --------------------------------------------


def test_hparams_names_omega_and_its_bound_when_pi_is_out_of_the_solver_range(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from clearance_env.haines.compliant import PI_RUN_MAX, contact_groups
    from clearance_env.haines.compliant_criteria import scenario_contact
    from clearance_env.haines.hparams import haines_parameters
    from clearance_env.params import preset

    code, _, err = cli(capsys, "hparams", "--contact", "ln", "--omega", "0.01")
    assert one_line_status_2(code, err) and "--omega 0.01" in err and f"above {PI_RUN_MAX:g}" in err
    bound = float(re.search(r"--omega >= ([0-9.e+-]+) rad/s", err).group(1))
    sc = preset().with_contact(law="ln", stiffness=None).with_omega(bound)
    contact = scenario_contact(sc)
    pi = max(contact_groups(f, contact).pi for f in haines_parameters(sc).flypasts)
    assert pi == pytest.approx(PI_RUN_MAX, rel=5e-3)  # the bound is where Pi reaches the limit (3 digits)


# -- policy ---------------------------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def sac() -> tuple[object, dict]:
    pytest.importorskip("stable_baselines3")
    import torch

    from clearance_env.envs.sb3 import load_policy

    torch.set_num_threads(1)
    return load_policy(SAC_POLICY)


def test_policy_fills_the_conditions_not_given_with_the_reference(
    capsys: pytest.CaptureFixture[str], sac
) -> None:  # type: ignore[no-untyped-def]
    model, meta = sac
    code, out, err = cli(capsys, "policy", "--policy", str(SAC_POLICY), "--omega", "110", "--json")
    assert code == 0, err
    data = json.loads(out)
    assert data["conditions"] == {
        "omega": 110.0,
        "clearance": 5e-5,
        "stiffness": 1e8,
        "length_scale": 1.0,
        "mass_scale": 1.0,
    }
    env = gym.make("SliderCrankClearanceContextual-v1", envelope=meta["envelope"])
    obs, _ = env.reset(seed=123, options={"conditions": {"omega": 110.0, "clearance": 5e-5}})
    assert data["observation"] == pytest.approx(obs.tolist(), abs=0.0)
    expected = env.unwrapped.problem.bounds.from_unit(model.predict(obs, deterministic=True)[0])
    assert [data["design"][k] for k in "mab"] == pytest.approx(expected.tolist(), rel=1e-6)


def test_policy_warns_outside_the_envelope_and_refuses_where_the_observation_saturates(
    capsys: pytest.CaptureFixture[str], sac
) -> None:  # type: ignore[no-untyped-def]
    code, _, err = cli(capsys, "policy", "--policy", str(SAC_POLICY), "--omega", "130")
    assert code == 0 and "warning" in err and "outside the training envelope [80, 120]" in err
    code, _, err = cli(capsys, "policy", "--policy", str(SAC_POLICY), "--omega", "1000")
    assert one_line_status_2(code, err) and err.count("--omega") == 1 and "[40, 160]" in err


def test_envelope_check_refuses_exactly_where_the_env_clips_the_observation() -> None:
    pytest.importorskip("stable_baselines3")
    from clearance_env.envs.conditions import OBS_LIMIT
    from clearance_env.envs.sb3 import envelope_check

    env = gym.make("SliderCrankClearanceContextual-v1")
    space = env.unwrapped.conditions_space
    ref = {"omega": 100.0, "clearance": 5e-5, "stiffness": 1e8, "length_scale": 1.0, "mass_scale": 1.0}
    for name, values in (
        ("omega", np.linspace(20.0, 180.0, 41)),
        ("clearance", np.geomspace(2e-6, 1e-3, 41)),
    ):
        i = ("omega", "clearance").index(name)
        for v in values:
            cond = ref | {name: float(v)}
            lo, hi = space.ranges[name]
            x, a, b = np.log([v, lo, hi]) if name == "clearance" else (v, lo, hi)
            raw = 2.0 * (x - a) / (b - a) - 1.0
            assert space.normalize(cond)[i] == pytest.approx(float(np.clip(raw, -OBS_LIMIT, OBS_LIMIT)))
            if abs(raw) <= OBS_LIMIT - 1e-9:
                assert bool(envelope_check(space, cond)) is not (lo <= v <= hi)
            elif abs(raw) > OBS_LIMIT + 1e-9:
                with pytest.raises(ValueError, match=f"{name} = .* beyond what the policy observes"):
                    envelope_check(space, cond)


@pytest.mark.parametrize(
    ("sidecar", "match"),
    [
        ({"algo": "SAC", "env_id": "CartPole-v1"}, "env_id 'CartPole-v1' is not an environment"),
        ({"algo": "SAC", "env_id": "SliderCrankClearanceRefine-v0"}, "SliderCrankClearanceRefine-v0"),
        ([1, 2], "expected a JSON object"),
        ({"algo": "SAC", "envelope": {"omega": 80}}, "envelope"),
    ],
)
def test_policy_sidecar_of_another_kind_is_one_line(
    capsys: pytest.CaptureFixture[str], tmp_path: Path, sidecar: object, match: str
) -> None:
    pytest.importorskip("stable_baselines3")
    path = tmp_path / "p.zip"
    path.write_bytes(SAC_POLICY.read_bytes())
    (tmp_path / "p.json").write_text(json.dumps(sidecar))
    code, _, err = cli(capsys, "policy", "--policy", str(path))
    assert one_line_status_2(code, err) and match in err


# -- environments ----------------------------------------------------------------------------------------------


@pytest.mark.parametrize("vector", [False, True])
def test_reset_refuses_unknown_option_keys(vector: bool) -> None:
    kw = {"fidelity": "chart", "randomize": {"omega": (80.0, 120.0)}}  # v1: only an observed condition is set
    if vector:
        env = gym.make_vec(
            "SliderCrankClearance-v1", num_envs=2, vectorization_mode="vector_entry_point", **kw
        )
    else:
        env = gym.make("SliderCrankClearance-v1", **kw)
    with pytest.raises(ValueError, match=r"unknown key 'condition'; allowed keys: \('conditions',\)"):
        env.reset(seed=0, options={"condition": {"omega": 90.0}})
    _, info = env.reset(seed=0, options={"conditions": {"omega": 90.0}})
    assert np.all(np.asarray(info["conditions"]["omega"]) == 90.0)


def test_human_render_without_a_window_warns_naming_the_backend(monkeypatch: pytest.MonkeyPatch) -> None:
    mpl = pytest.importorskip("matplotlib")
    from clearance_env import render

    monkeypatch.setattr(mpl, "get_backend", lambda: "agg")
    env = gym.make("SliderCrankClearance-v1", fidelity="chart", render_mode="human")
    env.reset(seed=0)
    env.step(np.zeros(3, dtype=np.float32))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        env.render()
        env.render()
    messages = [str(w.message) for w in caught if "render_mode='human'" in str(w.message)]
    assert len(messages) == 1 and "'agg'" in messages[0] and "rgb_array" in messages[0]
    env.close()
    assert "warned" not in render._WINDOW


def test_drawing_a_frame_leaves_the_backend_alone() -> None:
    """rgb_array frames are drawn on their own canvas; forcing Agg here used to disable every 'human' window."""
    mpl = pytest.importorskip("matplotlib")
    import matplotlib.pyplot as plt

    from clearance_env.params import preset
    from clearance_env.render import design_frame

    before = mpl.get_backend()
    plt.switch_backend("svg")
    try:
        frame = design_frame(preset())
        assert mpl.get_backend() == "svg"
        assert frame.ndim == 3 and frame.shape[2] == 3 and frame.dtype == np.uint8 and frame.std() > 0
    finally:
        plt.switch_backend(before)


def test_pi_scaling_used_in_the_hint_is_exact() -> None:
    """Pi ~ 1/omega (no gravity in the flypast groups): the hparams hint's bound relies on it."""
    from clearance_env.haines.compliant import contact_groups
    from clearance_env.haines.compliant_criteria import scenario_contact
    from clearance_env.haines.hparams import haines_parameters
    from clearance_env.params import preset

    pis = []
    for omega in (10.0, 100.0):
        sc = preset().with_omega(omega)
        contact = scenario_contact(sc)
        pis.append([contact_groups(f, contact).pi for f in haines_parameters(sc).flypasts])
    assert all(math.isclose(a, 10.0 * b, rel_tol=1e-9) for a, b in zip(pis[0], pis[1], strict=True))


def test_hparams_at_a_crawl_speed_takes_the_rigid_limit(capsys: pytest.CaptureFixture[str]) -> None:
    """--omega 1e-4 puts Pi near 1e7 (Pi ~ 1/omega): the solver's kv threshold is then the rigid one to Pi^-2,
    instead of the old 'CompliantContact.pi must be in (0, 1e6]' refusal."""
    from clearance_env.haines.flypast import h1_threshold

    code, out, err = cli(capsys, "hparams", "--omega", "1e-4", "--json")
    assert code == 0, err
    for fp in json.loads(out)["flypasts"]:
        assert fp["Pi"] > 1e6
        rigid = h1_threshold(fp["h3"], fp["h2"]).h1_threshold
        assert fp["h1_threshold_compliant"] == pytest.approx(rigid, rel=1e-8)

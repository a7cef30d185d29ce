"""The main job (``python -m baselines.compare --budget quick``) end to end: its robust claims."""

from __future__ import annotations

import json
import math

import pytest

from baselines.compare import run


@pytest.mark.slow
def test_quick_comparison(tmp_path) -> None:
    report = run("quick", tmp_path, seed=0)
    assert {p.name for p in tmp_path.iterdir()} >= {
        "comparison_quick.md",
        "comparison_quick.json",
        "comparison_quick.png",
    }
    assert json.loads((tmp_path / "comparison_quick.json").read_text())["budget"] == "quick"
    a = {(item["margin"], item["method"]): item for item in report["A"]}
    for margin in (0.0, 1.0, 1.4):
        for method in ("gradient projection (seed, chart)", "SLSQP (chart)"):
            j = a[(margin, method)]["judged"]
            assert j["chart_margin"] >= margin - 1e-3  # the chart constraint of eq. (33) holds
        # docs/design-problem.md: with the seed's objective the optimum sits on the mass bound (0.3 kg) at M=0
    assert a[(0.0, "gradient projection (seed, chart)")]["judged"]["m"] == pytest.approx(0.3, abs=1e-4)
    b = {item["method"]: item for item in report["B"]}
    original = b["original mechanism"]["judged"]
    assert original["rigid_losses_per_rev"] == pytest.approx(5.0)
    for item in report["B"]:
        res, j = item["result"], item["judged"]
        assert j["reward_rigid"] is not None and math.isfinite(j["reward_rigid"])
        if res is not None and res["nfev_sim"]:
            assert res["nfev_sim"] <= item["budget_calls"] + 1  # the budget (an SB3 agent's final policy: +1)
            assert j["reward_rigid"] > original["reward_rigid"]  # every method beats doing nothing
    # D: the quick budget designs without the dense verification (minutes a design: the full budget's and the
    # design command's); the rigid chart's optimum is the lightest, 0.51 x the published design's J
    # (docs/baselines.md), because it knows neither contact stiffness nor link flexibility
    d = {row["method"].split(" (")[0]: row for row in report["D"]["rows"]}
    seed = report["D"]["rows"][0]
    assert seed["method"].startswith("seed Table 2") and all(r["passed"] is None for r in d.values())
    assert report["D"]["verification"] is None
    assert d["envelope-chart-slsqp"]["J"] == pytest.approx(0.51 * seed["J"], rel=0.01)


def test_seeds_option_sets_the_seeds_of_part_b(tmp_path) -> None:
    """--seeds N runs every black-box and RL method of part B on seeds seed .. seed + N - 1."""
    from baselines.compare import BUDGETS, build_tasks, main

    def part_b_seeds(tasks: list[dict]) -> dict[str, list[int]]:
        out: dict[str, list[int]] = {}
        for t in tasks:
            if t["section"] == "B" and t.get("budget_calls"):
                out.setdefault(t["method"], []).append(t["seed"])
        return {k: sorted(v) for k, v in out.items()}

    default = part_b_seeds(build_tasks("quick", 4, tmp_path))
    two = part_b_seeds(build_tasks("quick", 4, tmp_path, seeds=2))
    assert all(v == list(range(4, 4 + BUDGETS["quick"]["seeds"])) for v in default.values())
    assert set(two) == set(default) and all(v == [4, 5] for v in two.values())
    with pytest.raises(ValueError, match=r"seeds = 0 must be an integer in \[1, 50\]"):
        build_tasks("quick", 0, tmp_path, seeds=0)
    with pytest.raises(SystemExit) as exc:
        main(["--seeds", "51", "--out", str(tmp_path)])
    assert exc.value.code == 2


def test_main_says_where_it_writes(tmp_path, monkeypatch, capsys) -> None:
    """``python -m baselines.compare`` names every file it wrote at the end (the run itself replaced: its
    outputs are tested above)."""
    import baselines.compare as compare

    seen = {}
    monkeypatch.setattr(
        compare, "run", lambda budget, out, *a, **k: seen.update(out=out) or {"markdown": "#"}
    )
    out = tmp_path / "demo"
    assert compare.main(["--budget", "full", "--out", str(out), "--quiet"]) == 0
    cap = capsys.readouterr()
    assert seen["out"] == out
    assert "writing into" not in cap.err  # a failing start (e.g. no Ray cluster) stays one line
    last = cap.out.splitlines()[-1]
    assert last.startswith("wrote ") and f"{out.resolve()}/comparison_full.md" in last
    assert f"{out.resolve()}/policies/sac_contextual.zip" in last

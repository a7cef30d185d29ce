"""The protocol's report: the table of every method on a tier, from the stages' JSON (:mod:`baselines.protocol`).

``python -m baselines.protocol report --tier contextual`` writes ``results/protocol/<tier>/report.md`` (and
``report.json``, and ``calls.png`` with the extra ``plot``). Methods whose stage has not run are left out, and the
report says which.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from typing import Any

import numpy as np

from clearance_env.envs.sequential import FIDELITY_COST_S

from .protocol import EPISODIC, RESULTS, SIZES, TIERS, VECTORIZED, _out
from .statistics import (
    iqm,
    normalized_scores,
    probability_of_improvement,
    stratified_bootstrap_ci,
    stratified_bootstrap_ci_pair,
)

__all__ = ["collect", "write_report"]


def _try(tier: str, stage: str) -> dict[str, Any] | None:
    path = _out(tier, stage)
    return json.loads(path.read_text()) if path.is_file() else None


def _rows(runs: list[dict[str, Any]], key: str | None = None) -> dict[str, np.ndarray]:
    pick = (lambda r: r[key]) if key else (lambda r: r)
    return {
        s: (np.array([pick(r)[s]["reward"] for r in runs]), np.array([pick(r)[s]["lost"] for r in runs]))
        for s in ("test", "outside")
    }


def _episode_cost(runs: list[dict[str, Any]], key: str | None = None) -> tuple[float, float] | None:
    """Mean trials and simulated seconds per test episode of roll-out runs (None for one-step scores)."""
    pick = (lambda r: r[key]) if key else (lambda r: r)
    test = [pick(r)["test"] for r in runs]
    if not test or "trials" not in test[0]:
        return None
    return float(np.mean([t["trials"] for t in test])), float(np.mean([t["cost_s"] for t in test]))


def _with_episodes(entry: dict[str, Any], cost: tuple[float, float] | None) -> dict[str, Any]:
    """``entry`` with the calls per new condition of an episodic tier: its episodes' trials and seconds."""
    if cost is not None:
        entry["per"] = int(cost[0]) if float(cost[0]).is_integer() else round(cost[0], 2)
        entry["per_s"] = cost[1]
    return entry


def collect(tier: str) -> dict[str, Any]:
    """Every method's reward and loss matrices ``(runs, conditions)`` with its simulator calls (on an episodic
    tier also the trials and simulated seconds per episode, ``per`` and ``per_s``, and the training cost in
    simulated seconds, ``train_s``)."""
    opt = _try(tier, "optima")
    if opt is None:
        raise ValueError(
            f"{_out(tier, 'optima')}: run the optima stage first (the normalized score needs it)"
        )
    methods: dict[str, dict[str, Any]] = {}
    ref = {s: (np.array(opt[s]["reward"]), np.array(opt[s]["reward"])) for s in ("test", "outside")}
    orig = opt["original"]
    episodic = tier in EPISODIC
    oracle = " (oracle: reads the hidden conditions)" if episodic else ""
    methods["original mechanism (no counterweight)"] = _with_episodes(
        dict(
            data={
                s: (np.array([orig[s]["reward"]]), np.array([orig[s]["lost"]])) for s in ("test", "outside")
            },
            train=0,
            per=0,
        ),
        _episode_cost([orig]),
    )
    fixed = _try(tier, "fixed")
    if fixed is not None:
        for key, name in (("nominal", "nominal optimum reused"), ("robust", "robust fixed design")):
            calls = int(np.mean([r["calls"] for r in fixed[key]]))
            methods[f"{name} (CMA-ES)"] = _with_episodes(
                dict(data=_rows(fixed[key]), train=calls, per=0), _episode_cost(fixed[key])
            )
    amort = _try(tier, "amortizers")
    budget = int(opt["budget"])
    if amort is not None:
        train = int(amort["subset"]) * int(amort["optimum_budget"])
        for key, name in (("linear", "linear regression on optima"), ("gp", "GP regression on optima")):
            methods[name + oracle] = _with_episodes(
                dict(data=_rows(amort[key]), train=train, per=0), _episode_cost(amort[key])
            )
        if amort["warm"]:
            wb = int(amort["warm_budget"])
            methods[f"CMA-ES warm-started from the linear rule ({wb} calls)"] = dict(
                data={
                    "test": (
                        np.array([w["reward"] for w in amort["warm"]]),
                        np.array([w["lost"] for w in amort["warm"]]),
                    )
                },
                train=train,
                per=wb,
            )
            hist = [h for h in opt["test"]["history"] if h[0] <= wb]
            if hist:
                cold_calls, cold = hist[-1]
                methods[f"CMA-ES from the centre ({cold_calls} calls)"] = dict(
                    data={"test": (np.array([cold]), None)}, train=0, per=int(cold_calls)
                )
    if amort is not None and amort.get("episode_cma"):
        run_list = amort["episode_cma"]
        tb = int(run_list[0]["trial_budget"])
        methods[f"CMA-ES within the episode ({tb} trials, conditions hidden)"] = _with_episodes(
            dict(data=_rows(run_list), train=0, per=0), _episode_cost(run_list)
        )
    methods[f"per-condition optimum (CMA-ES, {budget} calls)"] = dict(
        data={s: (np.array([ref[s][0]]), np.array([opt[s]["lost"]])) for s in ("test", "outside")},
        train=0,
        per=budget,
    )
    agents = _try(tier, "agents")
    if agents is not None:
        for algo in ("SAC", "TD3", "PPO"):
            runs = agents.get(algo) or []
            if not runs:
                continue
            calls = int(np.mean([r["train_calls"] for r in runs]))
            for which in ("selected", "final"):
                entry = _with_episodes(
                    dict(data=_rows(runs, which), train=calls, per=0), _episode_cost(runs, which)
                )
                if "train_cost_s" in runs[0]:
                    entry["train_s"] = float(np.mean([r["train_cost_s"] for r in runs]))
                methods[f"{algo} ({which} checkpoint)"] = entry
    original = {s: np.array(orig[s]["reward"]) for s in ("test", "outside")}
    # the best design known for each condition: the CMA-ES optimum, or no counterweight where that is better
    optimum = {s: np.maximum(np.array(opt[s]["reward"]), original[s]) for s in ("test", "outside")}
    return {"methods": methods, "original": original, "optimum": optimum, "optima": opt, "agents": agents}


def _ci(x: np.ndarray, stat: Any = iqm, reps: int = 2000) -> tuple[float, float, float]:
    return stratified_bootstrap_ci(x, stat, reps=reps, seed=0)


def _fmt(ci: tuple[float, float, float] | None, spec: str = ".3f") -> str:
    if ci is None:
        return "-"
    p, lo, hi = ci
    return f"{p:{spec}} [{lo:{spec}}, {hi:{spec}}]"


def summarize(tier: str, reps: int = 2000) -> dict[str, Any]:
    """Per method: runs, calls, IQM of the normalized score and of the reward with CIs, P(improvement) over the best
    fixed design, loss rates; and the break-even number of new conditions against per-condition CMA-ES."""
    col = collect(tier)
    methods, r0, r1 = col["methods"], col["original"], col["optimum"]
    episodic = tier in EPISODIC
    fixed = [k for k in methods if k.startswith(("nominal", "robust"))]
    best_fixed = max(fixed, key=lambda k: iqm(methods[k]["data"]["test"][0])) if fixed else None
    # the normalized score is undefined (0 / 0) where no counterweight is already the best design known
    keep = {s: r1[s] > r0[s] for s in ("test", "outside")}
    kt = keep["test"]
    hist = col["optima"]["test"]["history"]
    curve = [
        (c, iqm(normalized_scores(np.array(h)[None, kt], r0["test"][kt], r1["test"][kt]))) for c, h in hist
    ]
    rows = []
    for name, m in methods.items():
        row: dict[str, Any] = {
            "method": name,
            "runs": int(m["data"]["test"][0].shape[0]),
            "train_calls": m["train"],
        }
        row["calls_per_condition"] = m["per"]
        if episodic:
            rigid = FIDELITY_COST_S["rigid"]  # simulated seconds of one rigid-link call
            row["simulated_s_per_condition"] = m.get("per_s", m["per"] * rigid)
            row["training_simulated_s"] = m.get("train_s", m["train"] * rigid)
        for s in ("test", "outside"):
            if s not in m["data"]:
                continue
            rew, lost = m["data"][s]
            k = keep[s]
            norm = normalized_scores(rew[:, k], r0[s][k], r1[s][k])
            row[f"{s}_normalized"] = _ci(norm, reps=reps)
            row[f"{s}_reward"] = _ci(rew, reps=reps)
            if lost is not None:
                row[f"{s}_loss_rate"] = _ci(lost.astype(float), lambda x: float(np.mean(x)), reps=reps)
        if best_fixed is not None and name != best_fixed:
            row["p_improvement"] = stratified_bootstrap_ci_pair(
                m["data"]["test"][0],
                methods[best_fixed]["data"]["test"][0],
                probability_of_improvement,
                reps=1000,
            )
        if m["train"] > 0:
            s_norm = row["test_normalized"][0]
            reach = [c for c, v in curve if v >= s_norm]
            if reach and reach[0] > m["per"]:
                row["break_even_conditions"] = m["train"] / (reach[0] - m["per"])
                row["matching_cma_calls"] = reach[0]
            else:
                row["break_even_conditions"] = None
        rows.append(row)
    return {
        "tier": tier,
        "env_id": TIERS[tier][0],
        "best_fixed": best_fixed,
        "rows": rows,
        "cma_curve": curve,
        "normalized_excluded": {s: int((~keep[s]).sum()) for s in keep},
    }


def _seeds_run(agents: Mapping[str, Any]) -> str:
    """The training seeds each agent actually ran, e.g. ``"SAC 10 seeds (0-9), TD3 10 seeds (0-9)"``."""
    parts = []
    for algo in ("SAC", "TD3", "PPO"):
        seeds = sorted(int(r["seed"]) for r in agents.get(algo) or [])
        if seeds:
            contiguous = len(seeds) > 1 and seeds == list(range(seeds[0], seeds[-1] + 1))
            span = f"{seeds[0]}-{seeds[-1]}" if contiguous else ", ".join(map(str, seeds))
            parts.append(f"{algo} {len(seeds)} seed{'s' if len(seeds) > 1 else ''} ({span})")
    return ", ".join(parts) if parts else "no run finished"


def _markdown(summary: dict[str, Any], col: dict[str, Any]) -> str:
    t = summary["tier"]
    episodic = t in EPISODIC
    extra_head = " simulated s per new condition | training simulated s |" if episodic else ""
    lines = [
        f"# Evaluation protocol, tier `{t}` (`{summary['env_id']}`)",
        "",
        f"Written by `python -m baselines.protocol report --tier {t}` from `results/protocol/{t}/*.json`. "
        f"{SIZES['test']} test conditions inside the envelope, {SIZES['outside']} outside (scored apart). "
        "IQM over runs x conditions with stratified-bootstrap 95 % intervals; normalized score "
        "0 = original mechanism, 1 = per-condition CMA-ES optimum; P(improvement) over the best fixed design "
        f"({summary['best_fixed']}); loss rate = fraction of run-condition pairs with a contact loss. "
        "The normalized score leaves out the conditions where no counterweight is already the best design known "
        f"(0 / 0): {summary['normalized_excluded']['test']} inside, {summary['normalized_excluded']['outside']} "
        "outside.",
        "",
    ]
    if episodic:
        lines += [
            "Episodic tier: each condition is one episode, set by `reset(options=...)` and not observed; the "
            "method's final design is scored by the scorer of the one-step tiers (the same reward, rigid links, "
            "4 revolutions), so normalized scores compare with tier `contextual`. Calls per new condition are "
            "the episode's trials; a rule proposing one design at every step (fixed designs, regressions) is "
            "scored on that design. Simulated seconds: the environment's `info['cost_s']` (0.001 chart, 0.01 "
            "rigid, 0.2 flexible); a rigid call elsewhere counts 0.01 s.",
            "",
        ]
    lines += [
        "| method | runs | training calls | calls per new condition | IQM normalized (inside) | IQM reward "
        "(inside) | P(improvement) | loss rate (inside) | IQM normalized (outside) | loss rate (outside) | "
        "break-even conditions |" + extra_head,
        "|---|---|---|---|---|---|---|---|---|---|---|" + ("---|---|" if episodic else ""),
    ]
    for r in summary["rows"]:
        be = r.get("break_even_conditions", "-")
        be_text = (
            "-"
            if be == "-"
            else ("never" if be is None else f"{be:.0f} (CMA-ES needs {r['matching_cma_calls']})")
        )
        lines.append(
            f"| {r['method']} | {r['runs']} | {r['train_calls']} | {r['calls_per_condition']} | "
            f"{_fmt(r.get('test_normalized'))} | {_fmt(r.get('test_reward'))} | "
            f"{_fmt(r.get('p_improvement'), '.2f')} | "
            f"{_fmt(r.get('test_loss_rate'), '.2f')} | {_fmt(r.get('outside_normalized'))} | "
            f"{_fmt(r.get('outside_loss_rate'), '.2f')} | {be_text} |"
            + (
                f" {r['simulated_s_per_condition']:.3g} | {r['training_simulated_s']:.3g} |"
                if episodic
                else ""
            )
        )
    agents = col["agents"]
    lines += [
        "",
        "Break-even: the number of new conditions beyond which the amortizer's total simulator calls "
        "(training + per condition) are fewer than per-condition CMA-ES reaching the same IQM normalized "
        "score (from the optimum runs' best-so-far curve).",
    ]
    if agents is not None:
        lines += [
            "",
            f"Agents: {_seeds_run(agents)}; {agents['steps']} training steps per run "
            f"({'4 batched environments' if t in VECTORIZED else '4 environments, SB3 DummyVecEnv'}), "
            f"evaluated on the {SIZES['validation']} validation conditions every "
            f"{agents['steps'] // agents['checkpoints']} steps; the selected checkpoint has the best mean "
            "validation reward. Training calls include the validation evaluations. The run writes the final "
            f"policies to `results/protocol/{t}/policies/`.",
        ]
    missing = [s for s in ("fixed", "amortizers", "agents") if _try(t, s) is None]
    if missing:
        lines += ["", f"Stages not run: {', '.join(missing)}."]
    return "\n".join(lines) + "\n"


def _figure(summary: dict[str, Any], path: Any) -> None:
    try:
        import matplotlib

        matplotlib.use("Agg", force=False)
        from matplotlib.figure import Figure
    except ImportError:
        return
    n = SIZES["test"]
    fig = Figure(figsize=(11, 5))
    ax = fig.add_subplot()
    c, v = zip(*summary["cma_curve"], strict=True)
    ax.plot(np.array(c) * n, v, "k-", label="per-condition CMA-ES (calls x conditions)")
    points: dict[tuple[float, float], list[str]] = {}
    for r in summary["rows"]:
        if r["train_calls"] > 0 and "test_normalized" in r:
            total = float(r["train_calls"] + n * r["calls_per_condition"])
            label = r["method"]
            be = r.get("break_even_conditions")
            label += "" if be is None else f" (break-even {be:.0f} conditions)"
            points.setdefault((total, round(r["test_normalized"][0], 6)), []).append(label)
    for (total, score), labels in points.items():
        ax.plot([total], [score], "o")
        ax.annotate(
            "; ".join(labels), (total, score), fontsize=5.5, xytext=(4, -3), textcoords="offset points"
        )
    ax.set_xscale("log")
    ax.set_xlabel(f"simulator calls to design {n} new conditions (training + per condition)")
    ax.set_ylabel("IQM normalized score")
    ax.set_title(
        "break-even: new conditions beyond which the method costs fewer calls than CMA-ES at its score",
        fontsize=7,
    )
    ax.legend(fontsize=7, loc="lower left")
    fig.subplots_adjust(left=0.07, right=0.6, bottom=0.12, top=0.92)
    fig.savefig(path, dpi=130)


def write_report(tier: str, *, reps: int = 2000, figure: bool = True) -> str:
    """Write report.md, report.json (and calls.png with ``figure``); returns the markdown."""
    summary = summarize(tier, reps)
    text = _markdown(summary, collect(tier))
    out = RESULTS / tier
    (out / "report.md").write_text(text)
    (out / "report.json").write_text(json.dumps(summary, indent=1) + "\n")
    if figure:
        _figure(summary, out / "calls.png")
    return text

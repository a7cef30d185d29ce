"""The baseline comparison (the repository's main job): tables and figures in ``results/``.

    python -m baselines.compare --budget quick                 # about 2 minutes on 2 cores
    python -m baselines.compare --budget full --workers 2      # about 30-40 minutes; saves the trained policies
    python -m baselines.compare --budget full --replot         # redraw the figure from the saved JSON only

A. The seed's design method (section 2.3): gradient projection on Haines' rigid chart, objective Y0 (seed eq. 4),
   margins M = 0, 1.0, 1.4 (eq. 33), beside SLSQP on the same problem and the seed's own Table 2 designs; every
   design simulated with rigid and with flexible links (seed section 3).
B. Fixed conditions (the reference scenario), the well-posed objective J = Y0 + m l_ref^2 and the one reward
   (:mod:`clearance_env.rewards`): chart-based methods (gradient projection, SLSQP at physical chart margin 0.25)
   and simulator-in-the-loop methods at EQUAL simulator budgets over several seeds (mean +- sd): random search,
   Nelder-Mead, CMA-ES, Optuna TPE and the SB3 agents SAC, TD3 (with action noise) and PPO. For every agent both
   the best trial seen while training (what an optimizer is credited with) and the deployable deterministic
   policy's score. On fixed conditions this is a three-parameter bandit: black-box optimizers are the right tool.
C. Amortized design (:mod:`baselines.amortized`): SAC / TD3 / PPO policies trained on the contextual environment
   (speed 80-120 rad/s, clearance 25-100 um) against the reused nominal optimum, the best robust fixed design and
   per-condition optimization, on the package's held-out conditions: mean reward, conditions losing contact,
   cost of a new condition.
D. Robust verified design over the envelope of ``examples/paper.toml`` (:mod:`baselines.robust`), every method
   judged by the same flexible-link verification.

Every section is a list of independent tasks (one method and seed each) run by ``--executor`` (``local``,
``process`` with ``--workers``, or ``ray``): the numbers do not depend on it. Writes
``comparison_<budget>.{md,json,png}`` into ``--out`` (default results/), all or nothing; with ``--budget full`` also
``policies/<algo>_contextual.zip`` (seed 0). Deterministic for a given ``--seed``.
"""

from __future__ import annotations

import importlib.util
import math
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from clearance_env import __version__
from clearance_env._io import atomic_outputs, check_output_dir, ensure_dir
from clearance_env.cli._common import CliParser
from clearance_env.design import CounterweightProblem
from clearance_env.params import SEED_TABLE2_DESIGNS, preset
from clearance_env.render import require_matplotlib
from clearance_env.rewards import reward_terms
from clearance_env.sweep import is_interrupt

from . import amortized
from .methods import (
    RL_ALGOS,
    RewardFunction,
    chart_gradient_projection,
    chart_slsqp,
    cma_es,
    nelder_mead,
    optuna_tpe,
    random_search,
    sb3_agent,
)

BUDGETS: dict[str, dict[str, Any]] = {
    "quick": {
        "seeds": 3,
        "sim_calls": 100,
        "rl_steps": 100,
        "amortized_seeds": 2,
        "amortized_steps": 256,
        "fixed_budget": 40,
        "train_conditions": 6,
        "per_condition_budget": 30,
    },
    "full": {
        "seeds": 5,
        "sim_calls": 1000,
        "rl_steps": 2000,
        "amortized_seeds": 3,
        "amortized_steps": 10000,
        "fixed_budget": 300,
        "train_conditions": 16,
        "per_condition_budget": 300,
    },
}
SEED_MARGINS = (0.0, 1.0, 1.4)
PHYSICAL_MARGIN = 0.25
X0 = np.array([0.1, 0.0, 0.0])
"""Initial design of the chart-based methods and of Nelder-Mead (the seed does not give its own)."""
BLACK_BOX = {
    "random search": random_search,
    "Nelder-Mead": nelder_mead,
    "CMA-ES": cma_es,
    "Optuna TPE": optuna_tpe,
}


def judge(
    design: np.ndarray, problem_rigid: CounterweightProblem, problem_flex: CounterweightProblem | None
) -> dict[str, Any]:
    """One final design through the same evaluations: chart, rigid (and flexible) simulation, reward."""
    x = np.asarray(design, dtype=float)
    rigid = problem_rigid.evaluate(x)
    reward = RewardFunction(problem_rigid)
    fp = rigid.haines.critical_flypast
    well_posed = CounterweightProblem(problem_rigid.scenario, objective="mass-and-inertia")
    out: dict[str, Any] = {
        "m": float(x[0]),
        "a": float(x[1]),
        "b": float(x[2]),
        "Y0": float(x[0] * (x[1] ** 2 + x[2] ** 2)),
        "J_mass_and_inertia": well_posed.objective(x),
        "h1": fp.h1,
        "h2": fp.h2,
        "h3": fp.h3,
        "chart_margin": fp.margin,
        "physical_margin": fp.physical_margin,
    }
    evaluations = {"rigid": rigid, "flexible": None if problem_flex is None else problem_flex.evaluate(x)}
    for tag, ev in evaluations.items():
        st = None if ev is None else ev.statistics
        out[f"{tag}_losses_per_rev"] = None if st is None else st.loss_events_per_rev
        out[f"{tag}_free_flight"] = None if st is None else st.free_flight_fraction
        out[f"{tag}_min_force"] = None if st is None else st.min_contact_force
        out[f"{tag}_max_force"] = None if st is None else st.max_contact_force
        out[f"{tag}_min_force_ratio"] = None if st is None else st.min_force_ratio
    # the env's reward with rigid links, on the problem's objective (from the same rigid run)
    ratio = reward.ratio(x)
    out["reward_rigid"] = reward_terms(
        problem_rigid.objective(x), rigid, reward.weights, shaking_force_ratio=ratio
    )["reward"]
    return out


def _summary(res: Any) -> dict[str, Any]:
    keep = (
        "method",
        "fun",
        "nit",
        "nfev_chart",
        "nfev_sim",
        "success",
        "status",
        "message",
        "wall_time_s",
        "maxcv",
    )
    out = {k: (res[k].item() if hasattr(res[k], "item") else res[k]) for k in keep if k in res}
    out["x"] = [float(v) for v in res.x]
    for key in ("policy_design", "policy_reward"):
        if key in res:
            v = res[key]
            out[key] = [float(u) for u in v] if np.ndim(v) else float(v)
    return out


# -- tasks (top-level functions: the executors pickle them) ------------------------------------------------
def run_task(task: dict[str, Any]) -> dict[str, Any]:
    """One comparison task (a section, a method, a seed) -> one JSON-ready row."""
    section = task["section"]
    t0 = time.perf_counter()
    if section == "A":
        row = _section_a()
    elif section == "B":
        row = _section_b(task)
    elif section == "C":
        row = _section_c(task)
    elif section == "D":
        from .robust import robust_task

        row = {"entry": robust_task(task["task"])}
    else:  # pragma: no cover - tasks are built below
        raise ValueError(f"unknown section {section!r}")
    row.setdefault("wall_time_s", time.perf_counter() - t0)
    return {**task, **row}


def _section_a() -> dict[str, Any]:
    sc = preset("paper")
    rigid = CounterweightProblem(sc, objective="seed", fidelity="rigid")
    flex = CounterweightProblem(sc, objective="seed", fidelity="flexible")
    items = []
    for margin in SEED_MARGINS:
        for method in (chart_gradient_projection, chart_slsqp):
            res = method(rigid, X0, margin=margin)
            items.append(
                {
                    "margin": margin,
                    "method": res.method,
                    "result": _summary(res),
                    "judged": judge(res.x, rigid, flex),
                }
            )
        table = SEED_TABLE2_DESIGNS[f"margin-{margin:.1f}"]
        j = judge(np.array([table.mass, table.a, table.b]), rigid, flex)
        items.append({"margin": margin, "method": "seed Table 2", "result": None, "judged": j})
    return {"items": items}


def _section_b(task: dict[str, Any]) -> dict[str, Any]:
    sc = preset("paper")
    rigid = CounterweightProblem(sc, objective="mass-and-inertia", fidelity="rigid")
    flex = (
        CounterweightProblem(sc, objective="mass-and-inertia", fidelity="flexible")
        if task["judge_flexible"]
        else None
    )
    method, seed, budget = task["method"], task["seed"], task["budget_calls"]
    if method == "gradient projection (chart)":
        res = chart_gradient_projection(rigid, X0, margin=PHYSICAL_MARGIN, kind="physical")
    elif method == "SLSQP (chart)":
        res = chart_slsqp(rigid, X0, margin=PHYSICAL_MARGIN, kind="physical")
    elif method == "original mechanism":
        return {"judged": judge(np.zeros(3), rigid, flex), "result": None}
    elif method in BLACK_BOX:
        kw = {"x0": X0} if method == "Nelder-Mead" else {}
        res = BLACK_BOX[method](rigid, budget, seed=seed, **kw)
    elif method in RL_ALGOS:
        res = sb3_agent(rigid, budget, algo=method, seed=seed, tensorboard_log=task.get("tensorboard"))
    else:  # pragma: no cover
        raise ValueError(f"unknown method {method!r}")
    out = {"result": _summary(res), "judged": judge(res.x, rigid, flex)}
    if "history" in res and res.get("nfev_sim", 0):
        out["curve"] = [(int(c), float(r)) for c, r, *_ in res.history]
    if "policy_design" in res:
        out["policy_judged"] = judge(res.policy_design, rigid, flex)
    return out


def _section_c(task: dict[str, Any]) -> dict[str, Any]:
    cfg = BUDGETS[task["budget"]]
    if task["method"] in RL_ALGOS:
        save = task.get("save")
        return amortized.train_policy(
            task["method"], cfg["amortized_steps"], task["seed"], save=None if save is None else Path(save)
        )
    if task["method"] == "fixed designs":
        return {
            "rows": amortized.fixed_design_baselines(
                cfg["fixed_budget"], cfg["train_conditions"], task["seed"]
            )
        }
    return amortized.per_condition_optimum(cfg["per_condition_budget"], task["seed"])


_COST = {"A": 2, "B": 1, "C": 3, "D": 3}
"""Rough relative cost of a task by section, to start the long ones first on parallel executors."""


def budget_config(budget: str, seeds: int | None = None) -> dict[str, Any]:
    """The budget's settings, with the number of seeds of part B replaced by ``seeds`` when given."""
    cfg = dict(BUDGETS[budget])
    if seeds is not None:
        if isinstance(seeds, bool) or not isinstance(seeds, int) or not 1 <= seeds <= 50:
            raise ValueError(f"seeds = {seeds!r} must be an integer in [1, 50]")
        cfg["seeds"] = seeds
    return cfg


def build_tasks(
    budget: str, seed: int, out_dir: Path, tensorboard: str | None = None, seeds: int | None = None
) -> list[dict[str, Any]]:
    """Every task of the comparison, numbered in report order (``"order"``) and listed longest first."""
    cfg = budget_config(budget, seeds)
    tasks: list[dict[str, Any]] = [{"section": "A"}]
    chart_methods = ("gradient projection (chart)", "SLSQP (chart)", "original mechanism")
    for method in chart_methods:
        tasks.append(
            {"section": "B", "method": method, "seed": seed, "budget_calls": 0, "judge_flexible": True}
        )
    for method in (*BLACK_BOX, *RL_ALGOS):
        for k in range(cfg["seeds"]):
            task = {
                "section": "B",
                "method": method,
                "seed": seed + k,
                "budget_calls": cfg["rl_steps"] if method in RL_ALGOS else cfg["sim_calls"],
                "judge_flexible": k == 0,
            }
            if tensorboard and method in RL_ALGOS:
                task["tensorboard"] = tensorboard
            tasks.append(task)
    for algo in RL_ALGOS:
        for k in range(cfg["amortized_seeds"]):
            task = {"section": "C", "method": algo, "seed": seed + k, "budget": budget}
            if budget == "full" and k == 0:
                task["save"] = str(out_dir / "policies" / f"{algo.lower()}_contextual.zip")
            tasks.append(task)
    tasks.append({"section": "C", "method": "fixed designs", "seed": seed, "budget": budget})
    tasks.append({"section": "C", "method": "per-condition", "seed": seed, "budget": budget})
    from .robust import robust_tasks

    tasks += [{"section": "D", "task": t} for t in robust_tasks(budget, seed)]
    for k, task in enumerate(tasks):
        task["order"] = k
    heavy = lambda t: (  # noqa: E731
        t["section"] == "D" and t["task"]["kind"] == "multi-fidelity",
        t.get("method") in RL_ALGOS,
        _COST[t["section"]],
    )
    return sorted(tasks, key=heavy, reverse=True)


def run(
    budget: str,
    out_dir: Path,
    seed: int = 0,
    *,
    executor: str = "process",
    workers: int | None = None,
    address: str | None = None,
    tensorboard: str | None = None,
    progress: bool = True,
    seeds: int | None = None,
) -> dict[str, Any]:
    """Run every task and write the report; returns it (with its Markdown under ``"markdown"``).

    ``seeds`` replaces the budget's number of seeds of part B (seeds ``seed .. seed + seeds - 1``)."""
    t_start = time.perf_counter()
    tasks = build_tasks(budget, seed, out_dir, tensorboard, seeds)
    rows = sorted(_execute(tasks, executor, workers, address, progress), key=lambda r: r["order"])
    from .robust import robust_report

    d_rows = [r for r in rows if r["section"] == "D"]
    d_lines, d_data = robust_report(
        budget, seed, [r["entry"] for r in d_rows], sum(r["wall_time_s"] for r in d_rows)
    )
    report: dict[str, Any] = {
        "budget": budget,
        "config": budget_config(budget, seeds),
        "seed": seed,
        "version": __version__,
        "executor": executor,
        "A": rows[0]["items"],
        "B": [r for r in rows if r["section"] == "B"],
        "C": [r for r in rows if r["section"] == "C"],
        "D": d_data,
        "D_lines": d_lines,
    }
    report["wall_time_s"] = time.perf_counter() - t_start
    report["markdown"] = _write(report, out_dir, budget)
    return report


def _execute(
    tasks: list[dict[str, Any]], executor: str, workers: int | None, address: str | None, progress: bool
) -> list[dict[str, Any]]:
    from clearance_env.sweep import run_sweep

    rows = run_sweep(
        run_task,
        tasks,
        executor=executor,
        workers=None if executor == "local" else workers,
        address=address,
        chunk_size=1,
        progress=progress,
        desc="comparison",
        initializer=_worker_init,
    )
    for row in rows:
        row.pop("index", None)
        row.pop("task_hash", None)
    return rows


def _worker_init() -> None:
    try:
        import torch

        torch.set_num_threads(1)  # 2 threads make SB3 5-10x slower on 2-core machines
    except ImportError:  # pragma: no cover - rl extra missing
        pass


# -- report ---------------------------------------------------------------------------------------------
def _fmt(v: Any, spec: str) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "-"
    return format(v, spec)


def _mean_sd(values: list[float], spec: str = ".3f") -> str:
    v = np.array([x for x in values if x is not None], dtype=float)
    if v.size == 0:
        return "-"
    return f"{v.mean():{spec}} +- {v.std(ddof=1) if v.size > 1 else 0.0:{spec}}"


def _design_row(name: str, res: Any, j: dict[str, Any], objective_key: str) -> str:
    return (
        f"| {name} | {_fmt(j['m'], '.4f')} | {_fmt(j['a'], '.4f')} | {_fmt(j['b'], '.4f')} | "
        f"{_fmt(j[objective_key], '.3e')} | {_fmt(j['chart_margin'], '.3f')} | "
        f"{_fmt(j['physical_margin'], '.3f')} | {_fmt(j['rigid_losses_per_rev'], '.2f')} | "
        f"{_fmt(j['rigid_min_force'], '.1f')} | {_fmt(j['flexible_losses_per_rev'], '.2f')} | "
        f"{_fmt(j['flexible_min_force'], '.1f')} | {_fmt(j['reward_rigid'], '.3f')} | "
        f"{res.get('nfev_chart', 0) if res is not None else '-'} | "
        f"{res.get('nfev_sim', 0) if res is not None else '-'} | "
        f"{_fmt(res.get('wall_time_s') if res is not None else None, '.1f')} |"
    )


HEADER = (
    "| method | m [kg] | a [m] | b [m] | {obj} | chart margin f-h3 | physical margin | rigid losses/rev "
    "| rigid min F [N] | flexible losses/rev | flexible min F [N] | reward (rigid) | chart evals | sim calls "
    "| wall [s] |\n|" + "---|" * 15
)


def _markdown(report: dict[str, Any], budget: str) -> list[str]:
    cfg = report["config"]
    lines = [
        "# Baseline comparison",
        "",
        f"Generated by `python -m baselines.compare --budget {budget}` (clearance-env {report['version']}, seed "
        f"{report['seed']}, executor {report['executor']}; {report['wall_time_s']:.0f} s). Reference scenario "
        "(docs/reference-scenario.md: 100 rad/s, e = 5e-5 m, Kelvin-Voigt k = 1e8 N/m, zeta = 0.1); rigid and "
        "flexible simulations: 4 revolutions, the first discarded. Reward (docs/environments.md): "
        "`-(J / 1e-3 + losses/rev + 10 free-flight + 10 max(0, 0.1 - contact margin))`, rigid links; the contact "
        "margin is the minimum contact force over the mean nominal bearing force while contact is kept.",
        "",
        "## A. The seed's method (gradient projection on Haines' rigid chart, objective Y0 = m (a^2 + b^2))",
        "",
        f"Constraint `f(h1, h2) - h3 >= M` at the critical flypast (seed eq. 33), initial design {X0.tolist()}.",
        "",
    ]
    for margin in SEED_MARGINS:
        lines += [f"### margin M = {margin}", "", HEADER.format(obj="Y0 [kg m^2]")]
        for item in report["A"]:
            if item["margin"] == margin:
                lines.append(_design_row(item["method"], item["result"], item["judged"], "Y0"))
        lines.append("")
    lines += [
        "The seed's objective is degenerate (docs/design-problem.md): a counterweight at the coupler's centre of mass "
        "costs no Y0 and helps contact, so the optima run into the box (the mass bound 0.3 kg, or a at -0.2 m) and "
        "use far more balancing inertia than the seed's Table 2 designs, whose chart margins (on our chart) fall "
        "short of the seed's M = 1.0 / 1.4.",
        "",
        "## B. Fixed conditions: every method at equal simulator budgets, well-posed objective J = Y0 + m (l3/2)^2",
        "",
        f"Chart-based: physical chart margin h1 / h1* - 1 >= {PHYSICAL_MARGIN} (no simulation). Black-box methods: "
        f"{cfg['sim_calls']} simulator calls; SB3 agents: {cfg['rl_steps']} environment steps (= simulator calls), "
        f"1 torch thread, TD3 with Gaussian action noise 0.2. {cfg['seeds']} seeds each: mean +- sd of the best "
        "reward, and for the agents of the deployable policy (the deterministic action after training). Designs "
        "(first seed) judged by the same rigid and flexible simulations.",
        "",
        "| method | best reward (mean +- sd) | deployable policy reward (mean +- sd) | J [kg m^2] | rigid losses/rev "
        "| rigid min F / mean F | flexible losses/rev | flexible min F [N] | sim calls | wall [s] (mean) |",
        "|" + "---|" * 10,
    ]
    by_method: dict[str, list[dict[str, Any]]] = {}
    for row in report["B"]:
        by_method.setdefault(row["method"], []).append(row)
    for method, rows in by_method.items():
        first = rows[0]
        j = first["judged"]
        best = [r["judged"]["reward_rigid"] for r in rows]
        deploy = [r["policy_judged"]["reward_rigid"] for r in rows if "policy_judged" in r]
        res = first["result"] or {}
        lines.append(
            f"| {method} | {_mean_sd(best)} | {_mean_sd(deploy) if deploy else '-'} | "
            f"{_fmt(j['J_mass_and_inertia'], '.3e')} | {_fmt(j['rigid_losses_per_rev'], '.2f')} | "
            f"{_fmt(j['rigid_min_force_ratio'], '.3f')} | {_fmt(j['flexible_losses_per_rev'], '.2f')} | "
            f"{_fmt(j['flexible_min_force'], '.1f')} | {res.get('nfev_sim', 0)} | "
            f"{_fmt(float(np.mean([r['wall_time_s'] for r in rows])), '.1f')} |"
        )
    lines += [
        "",
        "## C. Amortized design: conditions in, design out (held-out conditions)",
        "",
        f"Policies trained on `SliderCrankClearanceContextual-v1` (speed 80-120 rad/s, clearance 25-100 um; "
        f"{cfg['amortized_steps']} steps, 4 batched environments, {cfg['amortized_seeds']} seeds) and scored by their "
        "deployable deterministic actions on the 22 held-out conditions of `clearance_env.envs.HELD_OUT_CONDITIONS` "
        "(16 inside the envelope, 6 outside). Fixed designs: the nominal optimum (CMA-ES at the reference, "
        f"{cfg['fixed_budget']} calls) reused everywhere, and the robust fixed design (CMA-ES on the mean reward over "
        f"{cfg['train_conditions']} sampled training conditions). Upper bound: CMA-ES on each held-out condition "
        f"({cfg['per_condition_budget']} calls each).",
        "",
        "| method | mean reward, all 22 (mean +- sd) | inside (16) | outside (6) | conditions losing contact (of 22) "
        "| training simulations | simulations per new condition |",
        "|" + "---|" * 7,
    ]
    c_rows: dict[str, list[dict[str, Any]]] = {}
    for row in report["C"]:
        for r in row.get("rows", [row]):
            c_rows.setdefault(r["method"] if "rows" in row else row["method"], []).append(r)
    for method, rows in c_rows.items():
        lines.append(
            f"| {method} | {_mean_sd([r['mean_reward'] for r in rows])} | "
            f"{_mean_sd([r['mean_reward_inside'] for r in rows])} | "
            f"{_mean_sd([r['mean_reward_outside'] for r in rows])} "
            f"| {_mean_sd([r['conditions_losing_contact'] for r in rows], '.1f')} | "
            f"{int(np.mean([r['train_simulations'] for r in rows]))} | {rows[0]['cost_per_new_condition']} |"
        )
    if report["D_lines"]:
        lines += ["", *report["D_lines"]]
    lines += [
        "",
        f"Figure: `comparison_{budget}.png` (learning curves, designs, amortized learning curves).",
        "",
    ]
    return lines


def _write(report: dict[str, Any], out_dir: Path, budget: str) -> str:
    """Write ``comparison_<budget>.{md,json,png}`` atomically (all or nothing); returns the Markdown."""
    import json

    markdown = "\n".join(_markdown(report, budget))
    ensure_dir(out_dir)
    names = [out_dir / f"comparison_{budget}.{ext}" for ext in ("md", "json", "png")]
    with atomic_outputs(*names) as (md_tmp, json_tmp, png_tmp):
        md_tmp.write_text(markdown)
        json_tmp.write_text(json.dumps(report, indent=1, default=float))
        _figure(report, png_tmp)
    return markdown


def _figure(report: dict[str, Any], path: Path) -> None:
    from .figures import comparison_figure

    comparison_figure(report, path)


def replot(out_dir: Path, budget: str) -> Path:
    """Redraw ``comparison_<budget>.png`` in ``out_dir`` from its ``comparison_<budget>.json`` (no rerun)."""
    import json

    from clearance_env._io import atomic_output

    source = out_dir / f"comparison_{budget}.json"
    try:
        report = json.loads(source.read_text())
    except (OSError, ValueError) as exc:
        raise ValueError(f"--replot needs a readable report {source}: {exc}") from None
    target = out_dir / f"comparison_{budget}.png"
    with atomic_output(target) as tmp:
        _figure(report, tmp)
    return target


def _int_option(option: str, lo: int, hi: int, shown: str) -> Callable[[str], int]:
    """An argparse type: an integer ``option`` in [lo, hi] (``shown``: that range as the messages write it)."""
    import argparse

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{option} expects an integer in {shown}, got {text!r}"
            ) from None
        if not lo <= v <= hi:
            raise argparse.ArgumentTypeError(f"{option} = {v} must lie in {shown}")
        return v

    return parse


_seed = _int_option("--seed", 0, 2**31 - 1, "[0, 2**31)")
_seeds = _int_option("--seeds", 1, 50, "[1, 50]")
_workers = _int_option("--workers", 1, 1024, "[1, 1024]")


def main(argv: list[str] | None = None) -> int:
    parser = CliParser(prog="python -m baselines.compare", description=__doc__.splitlines()[0])
    parser.add_argument("--budget", choices=sorted(BUDGETS), default="quick")
    parser.add_argument(
        "--out", type=Path, default=Path("results"), help="output directory (default: results)"
    )
    parser.add_argument("--seed", type=_seed, default=0, help="first random seed, an integer in [0, 2**31)")
    parser.add_argument(
        "--seeds",
        type=_seeds,
        help="seeds per method in part B, an integer in [1, 50] (default: 3 quick, 5 full)",
    )
    parser.add_argument(
        "--executor",
        choices=("local", "process", "ray"),
        default="process",
        help="where the tasks run (default process)",
    )
    parser.add_argument("--workers", type=_workers, help="worker processes / Ray CPUs (default: all CPUs)")
    parser.add_argument(
        "--address", help="a running Ray cluster (with --executor ray; default: a local instance)"
    )
    parser.add_argument(
        "--tensorboard", metavar="DIR", help="write TensorBoard logs of the SB3 agents into DIR"
    )
    parser.add_argument("--quiet", action="store_true", help="no progress bar")
    parser.add_argument(
        "--replot",
        action="store_true",
        help="only redraw comparison_<budget>.png in --out from its comparison_<budget>.json (no rerun)",
    )
    args = parser.parse_args(argv)
    if args.replot:
        try:
            require_matplotlib()
            print(f"wrote {replot(args.out, args.budget)}")
        except (ValueError, ImportError) as exc:
            parser.error(str(exc))
        return 0
    try:
        check_output_dir(args.out)
        require_matplotlib()
        if args.executor == "ray" and importlib.util.find_spec("ray") is None:
            raise ImportError(
                "--executor ray needs the 'distributed' extra: pip install 'clearance-env[distributed]'"
            )
        if args.tensorboard and importlib.util.find_spec("tensorboard") is None:
            raise ImportError("--tensorboard needs the tensorboard package: pip install tensorboard")
    except (ValueError, ImportError) as exc:
        parser.error(str(exc))
    outputs = written_files(args.budget, args.out)
    try:
        report = run(
            args.budget,
            args.out,
            args.seed,
            executor=args.executor,
            workers=args.workers,
            address=args.address,
            tensorboard=args.tensorboard,
            progress=not args.quiet,
            seeds=args.seeds,
        )
    except ConnectionError as exc:  # e.g. --address auto with no Ray cluster running
        print(f"{parser.prog}: error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, SystemError) as exc:  # Ctrl-C: one line, the shell's status for SIGINT
        if not is_interrupt(exc):
            raise
        print(
            f"{parser.prog}: interrupted; no report written (the tasks keep no results file)", file=sys.stderr
        )
        return 130
    print(report["markdown"])
    print("wrote " + ", ".join(str(p.resolve()) for p in outputs))
    return 0


def written_files(budget: str, out_dir: Path) -> list[Path]:
    """The files a run of ``budget`` writes into ``out_dir`` (the trained policies with ``full``)."""
    names = [out_dir / f"comparison_{budget}.{ext}" for ext in ("md", "json", "png")]
    if budget == "full":
        names += [out_dir / "policies" / f"{algo.lower()}_contextual.zip" for algo in RL_ALGOS]
    return names


if __name__ == "__main__":
    sys.exit(main())

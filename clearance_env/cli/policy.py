"""``clearance-env policy``: the design a trained policy gives for operating conditions (needs the extra ``rl``).

A policy trained on ``SliderCrankClearanceContextual-v1`` (e.g. ``results/policies/sac_contextual.zip`` from
``python -m baselines.compare --budget full``) maps the observed conditions to a counterweight in one forward pass.
The conditions not given are those of the reference scenario (100 rad/s, 5e-5 m, 1e8 N/m). A condition outside the
policy's training envelope (its sidecar JSON) gives a warning on stderr (the design is an extrapolation); one beyond
what the policy observes (its normalized observation clipped: every such value would give the same design) is
refused. With ``--evaluate`` the design is also simulated (rigid links) and scored by the environment's reward.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ._common import CliError, print_json

ALGOS = ("SAC", "TD3", "PPO")
"""The algorithms ``--algo`` accepts (:data:`clearance_env.envs.sb3.POLICY_ALGOS`; not imported here, so that
``clearance-env --help`` loads no SB3)."""


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "policy",
        help="the design a trained policy gives for operating conditions",
        description=__doc__.splitlines()[0],
    )
    p.add_argument(
        "--policy", type=Path, required=True, metavar="PATH.zip", help="an SB3 model saved with .save()"
    )
    p.add_argument(
        "--algo", choices=ALGOS, help="its algorithm (default: from the JSON beside it, else tried)"
    )
    p.add_argument("--omega", type=float, metavar="W", help="crank speed [rad/s] (default: reference, 100)")
    p.add_argument(
        "--clearance", type=float, metavar="E", help="radial clearance [m] (default: reference, 5e-5)"
    )
    p.add_argument(
        "--stiffness", type=float, metavar="K", help="contact stiffness [N/m] (default: reference)"
    )
    p.add_argument("--evaluate", action="store_true", help="simulate the design (rigid links) and score it")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    try:
        import torch

        from ..envs.sb3 import load_policy, policy_design
    except ImportError:
        raise CliError("the policy command needs the 'rl' extra: pip install 'clearance-env[rl]'") from None
    torch.set_num_threads(1)
    model, meta = load_policy(args.policy, args.algo)
    given = {
        k: v
        for k, v in (("omega", args.omega), ("clearance", args.clearance), ("stiffness", args.stiffness))
        if v is not None
    }
    try:
        data = policy_design(model, meta, given, evaluate=args.evaluate) | {"policy": str(args.policy)}
    except ValueError as exc:
        named = next((k for k in given if str(exc).startswith((f"{k} = ", f"condition {k} = "))), None)
        raise CliError(str(exc) if named is None else f"--{named}: {exc}") from None
    for warning in data["warnings"]:
        print(f"clearance-env policy: warning: {warning}", file=sys.stderr)
    if args.json:
        print_json(data)
    else:
        d = data["design"]
        c = data["conditions"]
        print(
            f"{data['algo']} policy at omega={c['omega']:g} rad/s, e={c['clearance']:g} m: "
            f"m={d['m']:.4f} kg, a={d['a']:+.4f} m, b={d['b']:+.4f} m"
        )
        if args.evaluate:
            ev = data["evaluation"]
            print(
                f"  rigid simulation: reward {ev['reward']:.3f}, losses/rev {ev['loss_events_per_rev']:.3g}, "
                f"contact margin {ev['contact_margin']:+.3f}"
            )
    return 0

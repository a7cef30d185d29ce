r"""The robust reward of a design: the package's one reward (:mod:`clearance_env.rewards`) over an envelope.

``robust_reward`` evaluates a design over the envelope
(:func:`clearance_env.robust.envelope.evaluate_envelope`)
and scores it with :func:`clearance_env.rewards.reward_terms`, the *worst* envelope point's simulation
standing
for the contact part (losses per revolution, free-flight fraction, contact margin against the target margin)::

    r = -( w_J J / J_ref  +  w_L L_worst  +  w_F F_worst  +  w_M max(0, M* - M_worst) )

so an environment that calls it rewards exactly what the robust requirement asks (with ``M*`` =
``RewardWeights.target_margin``, set it to the requirement's ``min_force_ratio``). A failed worst-point
simulation
is charged as :mod:`clearance_env.rewards` charges a failed evaluation.
"""

from __future__ import annotations

from typing import Any

from numpy.typing import ArrayLike

from ..design import CounterweightProblem, DesignEvaluation
from ..haines.hparams import HainesAnalysis, haines_parameters
from ..rewards import RewardWeights, reward_terms, shaking_force_ratio
from .envelope import OperatingEnvelope, evaluate_envelope

__all__ = ["robust_reward"]


def robust_reward(
    problem: CounterweightProblem,
    envelope: OperatingEnvelope,
    design: ArrayLike,
    *,
    weights: RewardWeights | None = None,
    fidelity: str = "rigid",
    **evaluate_options: Any,
) -> dict[str, Any]:
    """The reward of ``design`` over ``envelope`` (module docstring).

    Parameters
    ----------
    problem : CounterweightProblem
        Mechanism and objective J.
    envelope : OperatingEnvelope
    design : array_like
        (m [kg], a [m], b [m]).
    weights : RewardWeights, optional
    fidelity : str
        Simulator of the envelope evaluation.
    **evaluate_options
        Passed to :func:`clearance_env.robust.envelope.evaluate_envelope` (``omega_samples``,
        ``revolutions``, ...).

    Returns
    -------
    dict
        The terms of :func:`clearance_env.rewards.reward_terms`, plus ``worst_point`` (dict),
        ``worst_margin`` and
        ``envelope`` (the :class:`clearance_env.robust.envelope.EnvelopeEvaluation`).
    """
    x = problem._design(design)
    ev = evaluate_envelope(problem.scenario, envelope, x, fidelity, **evaluate_options)
    for fid, n in ev.simulator_calls.items():
        problem.evaluation_counts[fid] += n
    worst = ev.worst
    sc = envelope.scenario_at(problem.scenario_for(x), worst.point)
    try:
        haines = haines_parameters(sc)
    except ValueError:  # no flypast: the simulation still scores the design
        haines = HainesAnalysis((), 0, sc.clearance, sc.omega)
    evaluation = DesignEvaluation(
        design=ev.design,
        fidelity=fidelity,
        objective=problem.objective(x),
        balancing_inertia=sc.counterweight.balancing_inertia,
        haines=haines,
        contact_lost=bool(worst.status != 0 or worst.loss_events_per_rev > 0.0),
        statistics=worst.statistics if worst.status == 0 else None,
        status=worst.status,
        message=worst.message,
    )
    w = weights or RewardWeights()
    ratio = shaking_force_ratio(sc) if w.balance_weight > 0.0 else None  # at the worst point's mechanism
    terms = reward_terms(problem.objective(x), evaluation, w, shaking_force_ratio=ratio)
    return {**terms, "worst_point": worst.point.as_dict(), "worst_margin": ev.worst_margin, "envelope": ev}

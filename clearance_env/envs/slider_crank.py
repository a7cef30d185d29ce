"""Gymnasium environments over :mod:`clearance_env.design`: place and size the counterweight.

The environments hold no physics: each step maps the action to a design and lets
:class:`clearance_env.envs.trials.DesignTrials` evaluate it at the episode's operating conditions
(:mod:`clearance_env.envs.conditions`) and score it with the one reward of :mod:`clearance_env.rewards`.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from typing import Any, SupportsFloat

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ..design import DesignBounds, DesignEvaluation
from ..params import FourBar, Scenario, SliderCrank
from ..rewards import RewardWeights
from ..robust.mechanism_file import CounterweightSpace
from .conditions import (
    CONDITIONS,
    CONTEXTUAL_ENVELOPE,
    FOUR_BAR_ENVELOPE,
    FULL_ENVELOPE,
    OBS_LIMIT,
    ConditionSpace,
    OutsideEnvelopeWarning,
    apply_conditions,
    reset_conditions,
)
from .trials import DesignTrials, resolve_mechanism, resolve_scenario

__all__ = [
    "SliderCrankClearanceContextualAllEnv",
    "SliderCrankClearanceContextualEnv",
    "SliderCrankClearanceContextualV0Env",
    "SliderCrankClearanceEnv",
    "SliderCrankClearanceRefineEnv",
    "SliderCrankClearanceRefineV0Env",
    "SliderCrankClearanceV0Env",
    "condition_flags",
]


def condition_flags(space: ConditionSpace, conditions: Mapping[str, float]) -> dict[str, bool]:
    """``out_of_envelope`` (a varying condition outside its range) and ``observation_clipped`` for ``info``."""
    return {
        "out_of_envelope": bool(space.outside(conditions)),
        "observation_clipped": space.clipped(conditions),
    }


def check_reset_conditions(
    space: ConditionSpace, given: Mapping[str, float] | None, refuse_unobserved: bool
) -> None:
    """Refuse (v1) the override of a condition ``space`` does not observe; ValueError naming it."""
    if refuse_unobserved:
        space.refuse_unobserved(given)


def warn_outside(space: ConditionSpace, conditions: Mapping[str, float]) -> None:
    """An :class:`OutsideEnvelopeWarning` when a varying condition lies outside its range."""
    if space.outside(conditions):
        warnings.warn(space.outside_message(conditions), OutsideEnvelopeWarning, stacklevel=3)


class _ClearanceDesignEnv(gym.Env[np.ndarray, np.ndarray]):
    """Shared machinery of the design environments (see their docstrings)."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 2}  # noqa: RUF012 (Gymnasium's API)
    refuse_unobserved = True
    """v1: ``reset(options=...)`` may not set a condition the observation does not carry (v0: it may)."""
    any_counterweights = False
    """Whether ``counterweights=`` may change the action size (the one-trial envs); else only (m, a, b)."""

    def __init__(
        self,
        scenario: Scenario | str = "paper",
        *,
        fidelity: str = "rigid",
        objective: str = "mass-and-inertia",
        bounds: DesignBounds | None = None,
        omega: float | None = None,
        clearance: float | None = None,
        contact_law: str | None = None,
        contact_stiffness: float | None = None,
        randomize: Mapping[str, tuple[float, float]] | None = None,
        revolutions: float = 4.0,
        inertia_weight: float = 1.0,
        loss_weight: float = 1.0,
        flight_weight: float = 10.0,
        margin_weight: float = 10.0,
        target_margin: float = 0.1,
        inertia_ref: float = 1e-3,
        balance_weight: float = 0.0,
        reference_length: float | None = None,
        simulation_options: Mapping[str, Any] | None = None,
        render_mode: str | None = None,
        mechanism: str | SliderCrank | FourBar | None = None,
        joint: str | None = None,
        counterweights: CounterweightSpace | None = None,
    ) -> None:
        if isinstance(balance_weight, bool) or not (
            isinstance(balance_weight, int | float)
            and math.isfinite(balance_weight)
            and balance_weight >= 0.0
        ):
            raise ValueError(f"balance_weight = {balance_weight!r} must be a finite number >= 0")
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode = {render_mode!r} must be one of {self.metadata['render_modes']}")
        base = resolve_mechanism(
            resolve_scenario(scenario, omega, clearance, contact_law, contact_stiffness), mechanism, joint
        )
        if render_mode is not None and not isinstance(base.mechanism, SliderCrank):
            raise ValueError(
                f"render_mode = {render_mode!r}: rendering draws the slider-crank only; use render_mode=None "
                f"for the {type(base.mechanism).__name__}"
            )
        if not isinstance(base.mechanism, SliderCrank):  # no render mode is offered (checkers read metadata)
            self.metadata = {**self.metadata, "render_modes": []}
        self.base_scenario = base
        self.trials = DesignTrials(
            base,
            fidelity=fidelity,
            objective=objective,
            bounds=bounds,
            reference_length=reference_length,
            revolutions=revolutions,
            simulation_options=simulation_options,
            reward_weights=RewardWeights(
                inertia_weight=inertia_weight,
                loss_weight=loss_weight,
                flight_weight=flight_weight,
                margin_weight=margin_weight,
                target_margin=target_margin,
                inertia_ref=inertia_ref,
                balance_weight=balance_weight,
            ),
            counterweights=counterweights,
        )
        if self.trials.action_size != 3 and not self.any_counterweights:
            raise ValueError(
                f"counterweights: {type(self).__name__} observes the design (m, a, b) of one counterweight; "
                f"a space of {self.trials.action_size} components is for the one-trial environments"
            )
        self.problem = self.trials.problem
        self.fidelity = fidelity
        self.conditions_space = ConditionSpace.around(base, randomize)
        self.inertia_ref = float(inertia_ref)
        self.render_mode = render_mode
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self.trials.action_size,), dtype=np.float32)
        self._conditions = self.conditions_space.lows()
        self._scenario = base
        self._last: DesignEvaluation | None = None

    # -- conditions -----------------------------------------------------------------------------------
    def _condition_features(self) -> np.ndarray:
        return self.conditions_space.normalize(self._conditions)

    # -- one trial ------------------------------------------------------------------------------------
    def _trial(self, action: np.ndarray) -> tuple[float, dict[str, Any]]:
        x = self.trials.design_from_action(action)
        reward, info, ev = self.trials.run(x[None], [self._scenario], [self._conditions])[0]
        info.update(condition_flags(self.conditions_space, self._conditions))
        self._last = ev
        return reward, info

    def _on_reset(self) -> None:
        """Per-environment state to clear at reset (nothing by default)."""

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[np.ndarray, dict[str, Any]]:
        given = reset_conditions(options)  # refused before any state changes
        space = self.conditions_space
        check_reset_conditions(space, given, self.refuse_unobserved)
        super().reset(seed=seed)
        drawn = space.sample(self.np_random)
        self._conditions = space.override(drawn, given)
        self._scenario = apply_conditions(self.base_scenario, self._conditions)
        self._last = None
        self._on_reset()
        warn_outside(space, self._conditions)
        info = {"conditions": dict(self._conditions), **condition_flags(space, self._conditions)}
        return self._obs(), info  # type: ignore[attr-defined]

    # -- rendering ------------------------------------------------------------------------------------
    def render(self) -> np.ndarray | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode (rgb_array or human)")
            return None
        from ..render import design_frame

        design = self._last.design if self._last is not None else (0.0, 0.0, 0.0)
        scenario = self._scenario.with_design(*design)
        result = None
        if (
            self._last is not None and self.fidelity != "chart"
        ):  # the trial kept no history: simulate it again
            result = self.problem.with_scenario(self._scenario).simulate(np.array(design), self.fidelity)
        frame = design_frame(scenario, result)
        if self.render_mode == "human":
            from ..render import show_frame

            show_frame(frame)
            return None
        return frame

    def close(self) -> None:
        if self.render_mode == "human":
            from ..render import close_window

            close_window()


class SliderCrankClearanceEnv(_ClearanceDesignEnv):
    """Size and place a counterweight so the clearance joint of a slider-crank keeps contact.

    ## Description
    The offset slider-crank of Yoon, Shim, Lee and Willmert (seed Table 1; docs/reference-scenario.md) has a
    revolute joint with radial clearance between crank and coupler. Near *flypasts*, instants where the
    bearing force sweeps past the origin, the journal can lose contact with the pin and hit it again.
    A counterweight ``(m, a, b)`` on the coupler changes the force and the generalized inertia at the
    joint (Haines' h1, h2, h3). One episode is one design trial: the action places and sizes the
    counterweight, the simulator (``fidelity``) runs the mechanism, and the reward trades the added
    mass and balancing inertia against measured contact losses and the contact-force margin. On fixed
    conditions this is a three-parameter bandit, where black-box optimizers are the right tool; RL earns its
    place when the conditions vary (``randomize``, or ``SliderCrankClearanceContextual-v1``): a policy then maps
    conditions to a design in one forward pass. Registered as ``SliderCrankClearance-v1``.

    With ``mechanism="four-bar"`` (registered as ``FourBarClearance-v1``) the mechanism is the crank-rocker
    :class:`clearance_env.params.FourBar` of ``examples/four_bar.toml`` (clearance at A by default, ``joint=``),
    simulated by the rigid clearance simulator; action, observation, reward and episode are as below
    (docs/environments.md, "The four-bar").

    ## Action Space
    ``Box(-1, 1, (3,), float32)``, mapped affinely to the physical bounds (``bounds``); values outside
    [-1, 1] are clipped; NaN, infinite or complex actions raise ``ValueError``. With ``counterweights=`` (a
    :class:`clearance_env.robust.mechanism_file.CounterweightSpace`) the action has one component per free
    field of its counterweights, in list order (``Box(-1, 1, (6,))`` for a coupler and a rocker counterweight),
    mapped onto their intervals; ``info["design_vector"]`` names them.

    | Num | Action                                          | Default physical range | Unit |
    |-----|-------------------------------------------------|------------------------|------|
    | 0   | counterweight mass m                            | [0, 0.3]               | kg   |
    | 1   | position a along the coupler (from its c.o.m.)  | [-0.2, 0.2]            | m    |
    | 2   | position b across the coupler (90 deg CCW)      | [-0.1, 0.1]            | m    |

    ## Observation Space
    ``Box(-3, 3, (5,), float32)``: the episode's operating conditions, each normalized over its ``randomize``
    range, ``2 (v - low) / (high - low) - 1`` (on the logarithm for clearance and stiffness), 0 when it is not
    randomized, clipped to [-3, 3] (conditions set outside the range by ``reset(options=...)`` stay visible). A
    fresh array is returned by every call. Without ``randomize`` every observation is zeros (a bandit).

    | Num | Observation                          | Unit            | Sampled      |
    |-----|--------------------------------------|-----------------|--------------|
    | 0   | crank speed omega                    | rad/s           | uniform      |
    | 1   | radial clearance e                   | m               | log-uniform  |
    | 2   | contact stiffness k                  | N/m (N/m^n, LN) | log-uniform  |
    | 3   | scale factor of link lengths         | -               | uniform      |
    | 4   | scale factor of link masses          | -               | uniform      |
    ## Rewards
    ``r = -(inertia_weight J / inertia_ref + loss_weight L + flight_weight F + margin_weight max(0, M* - M)
    + balance_weight F_rms / F_rms,0)`` (:mod:`clearance_env.rewards`), a Python float. ``J`` is the objective:
    ``"mass-and-inertia"`` (default)
    ``J = Y0 + m l_ref^2`` with ``Y0 = m (a^2 + b^2)`` (seed eq. 4) and ``l_ref`` = ``reference_length`` (default
    l3 / 2), or ``"seed"`` ``J = Y0``, which is degenerate (a heavy mass at the coupler's centre of mass is free
    and helps contact: docs/design-problem.md). ``L`` is the number of contact-loss events per steady revolution,
    ``F`` the free-flight fraction and ``M`` the contact margin (minimum contact force over the steady window
    divided by the mean nominal bearing force while contact is kept; minus ``F`` when it is lost), all measured by
    the simulator; ``M* = target_margin`` (0.1). With the ``"chart"`` fidelity, ``L`` is 1 when Haines' chart
    predicts a loss, ``F`` the shortfall of its physical margin and ``M`` that margin. Each term is in ``info``
    (``reward_inertia``, ``reward_loss``, ``reward_flight``, ``reward_margin``, ``reward_balance``). The optional
    balance term (``balance_weight``, default 0: no term, the reward as before) charges the shaking-force ratio
    ``F_rms / F_rms,0``: the RMS shaking force of the mechanism with the design's counterweights (all of them) over
    that of the bare mechanism, from the nominal analysis over one revolution (1 for no counterweight, 0 for a
    fully force-balanced four-bar; :func:`clearance_env.rewards.shaking_force_ratio`), in
    ``info["shaking_force_ratio"]`` (None when ``balance_weight`` is 0: not computed). It depends on the design
    only, not on the clearance simulation, and is charged on a failed trial too. What a good reward is, at the
    reference conditions: about -1 (the lightest designs that keep contact with a 10 % force margin, J ~ 1e-3
    kg m^2); the original mechanism (no counterweight) scores about -6.3 with rigid links (five losses a
    revolution). A failed simulation scores ``L = 10, F = 1, M = -1`` with the reason in ``info["failure"]``; a
    step never raises because of the physics.

    Several clearance joints (a scenario with ``extra_joints``, e.g. a mechanism file's ``[clearance] joints``):
    ``L`` is the sum of every joint's losses per revolution (a loss at any joint is charged), ``F`` the largest
    free-flight fraction and ``M`` the smallest contact margin, the worst joint's (chart fidelity: ``L`` counts
    the joints whose chart, the others ideal, predicts a loss). ``info["joints"]`` holds each joint's losses,
    free-flight fraction, contact margin and minimum force ratio, ``info["worst_joint"]`` the worst one; the
    ``clearance`` and ``stiffness`` conditions set the first clearance joint (``joint``) only.

    ## Starting State
    ``reset`` draws the operating conditions listed in ``randomize`` from ``self.np_random`` (one uniform number
    per condition of the table); ``reset(options={"conditions": {"omega": 95.0, "clearance": 6e-5}})`` sets
    randomized ones explicitly; any other key of ``options`` raises ``ValueError`` (naming it and the allowed
    keys). The observation is honest: setting a condition that is not randomized (observed as 0) to another
    value raises ``ValueError`` naming it, since the same observation would stand for other physics. A
    randomized condition set outside its range is accepted as an extrapolation and flagged:
    ``info["out_of_envelope"]`` (reset and step) is True and an
    :class:`clearance_env.envs.conditions.OutsideEnvelopeWarning` names it;
    ``info["observation_clipped"]`` is True where the observation saturates at +-3. The simulated mechanism
    always starts with the journal centred on the pin at the nominal velocities; the first simulated revolution
    is discarded.

    ## Episode End
    After one step: ``terminated=True``, ``truncated=False``.

    ## Arguments
    ``gymnasium.make("SliderCrankClearance-v1", fidelity="rigid", objective="mass-and-inertia", ...)``:

    * ``scenario``: a :class:`clearance_env.params.Scenario` or a preset name (default ``"paper"``).
    * ``fidelity``: ``"rigid"`` (default: rigid links, about 100 steps/s), ``"flexible"`` (the seed's full model,
      flexible links, about 5 steps/s) or ``"chart"`` (Haines' prediction only, no simulation).
    * ``objective``: ``"mass-and-inertia"`` (default) or ``"seed"``; ``reference_length``: l_ref [m].
    * ``bounds``: :class:`clearance_env.design.DesignBounds` of (m, a, b).
    * ``omega``, ``clearance``, ``contact_law`` (``"kv"``, ``"kv-eq32"``, ``"ln"``), ``contact_stiffness``:
      overrides of the scenario.
    * ``randomize``: ``{name: (low, high)}`` for any of ``omega``, ``clearance``, ``stiffness``, ``length_scale``,
      ``mass_scale``.
    * ``revolutions``: simulated revolutions (the first is discarded), default 4, in [2, 10000].
    * ``inertia_weight``, ``loss_weight``, ``flight_weight``, ``margin_weight``, ``target_margin``,
      ``inertia_ref``: the reward (:class:`clearance_env.rewards.RewardWeights`); ``balance_weight`` (finite,
      >= 0, default 0) the weight of the shaking-force ratio (the optional balance term, Rewards). ``objective``
      stays the counterweight cost J.
    * ``simulation_options``: keyword arguments for the simulator, e.g.
      ``{"options": IntegratorOptions(rtol=1e-8)}`` (checked at construction).
    * ``render_mode``: ``"rgb_array"`` (the mechanism at the critical flypast with the counterweight,
      beside the contact force over the last revolution) or ``"human"`` (the same in a window); slider-crank
      only (``ValueError`` for another mechanism).
    * ``mechanism``: ``"slider-crank"``, ``"four-bar"`` (``params.FourBar()``) or a ``SliderCrank``/``FourBar``
      instance, replacing the scenario's (None: keep it); ``joint``: the clearance joint (default the
      scenario's, ``"A"``); ``counterweights``: the design's counterweight space (default: the coupler's
      ``(m, a, b)`` within ``bounds``), whose objective sums ``m (a^2 + b^2)`` (+ ``m l_ref^2``) over the
      designed counterweights.

    The seed's own setting is one keyword away: ``fidelity="flexible", objective="seed"``.

    ## Vectorized
    ``gymnasium.make_vec("SliderCrankClearance-v1", num_envs=8, vectorization_mode="vector_entry_point")``
    evaluates the whole batch in one compiled, multi-threaded call
    (:class:`clearance_env.envs.vector.SliderCrankClearanceVectorEnv`, same-step autoreset); for
    Stable-Baselines3 wrap it with :class:`clearance_env.envs.sb3.VectorEnvAdapter`. In subprocess workers
    (``SubprocVecEnv``) write the id as ``"clearance_env:SliderCrankClearance-v1"`` so that the worker imports
    the package that registers it.

    ## Version History
    * v1 (later): ``balance_weight=``, the optional balance term (Rewards); at its default 0 every reward and
      every v1 number is unchanged (bit for bit) and ``info`` gains ``reward_balance = 0.0`` and
      ``shaking_force_ratio = None``.
    * v1 (later): ``mechanism=``, ``joint=``, ``counterweights=``; ``FourBarClearance-v1`` registered. The
      slider-crank's defaults, spaces and numbers are unchanged.
    * v1: honest observations. ``reset(options={"conditions": ...})`` refuses a condition that is not
      randomized (v0 simulated it while observing 0, so one observation stood for different physics);
      ``info["out_of_envelope"]``, ``info["observation_clipped"]`` and an ``OutsideEnvelopeWarning``
      flag conditions outside the ranges (v0 accepted them silently). Spaces, reward and dynamics unchanged:
      a v0 episode at observed conditions gives the same numbers in v1.
    * v0 (clearance-env 0.2, deprecated, still registered): defaults ``fidelity="rigid"``,
      ``objective="mass-and-inertia"``; the reward adds the contact-margin term (``margin_weight=10``,
      ``target_margin=0.1``); five observed conditions (omega,
      clearance, stiffness, length and mass scale factors) in ``Box(-3, 3)``; ``reset(options={"conditions":
      ...})``; a batched ``vector_entry_point``.
    * v0 (clearance-env 0.1): first release (flexible fidelity and the seed's objective by default, reward
      without the margin term, three observed conditions).
    """

    any_counterweights = True

    def __init__(self, scenario: Scenario | str = "paper", **kwargs: Any) -> None:
        super().__init__(scenario, **kwargs)
        self.observation_space = spaces.Box(-OBS_LIMIT, OBS_LIMIT, shape=(len(CONDITIONS),), dtype=np.float32)

    def _obs(self) -> np.ndarray:
        return self._condition_features().astype(np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        reward, info = self._trial(action)
        return self._obs(), reward, True, False, info


class SliderCrankClearanceContextualEnv(SliderCrankClearanceEnv):
    """Amortized design: the conditions change every episode and are observed; the policy maps them to a design.

    ## Description
    :class:`SliderCrankClearanceEnv` with operating conditions drawn per episode from an envelope (``envelope``,
    default :data:`clearance_env.envs.conditions.CONTEXTUAL_ENVELOPE`: crank speed 80-120 rad/s and clearance
    25-100 um, the other conditions at the reference scenario) and observed in normalized physical form. A
    trained policy is a design rule: conditions in, counterweight out, in one forward pass (no simulation);
    evaluate it with the package's evaluation protocol (:mod:`baselines.protocol`: held-out conditions drawn
    from a published seed, inside and outside the envelope scored apart) so that results are comparable.
    Registered as ``SliderCrankClearanceContextual-v1``; with ``mechanism="four-bar"`` as
    ``FourBarClearanceContextual-v1``, whose default envelope is
    :data:`clearance_env.envs.conditions.FOUR_BAR_ENVELOPE` (80-150 rad/s, 50-300 um: examples/four_bar.toml).

    ## Action Space
    As :class:`SliderCrankClearanceEnv`.

    ## Observation Space
    As :class:`SliderCrankClearanceEnv`, normalized over ``envelope``: within the envelope each varying condition
    lies in [-1, 1].

    ## Rewards
    As :class:`SliderCrankClearanceEnv`.

    ## Starting State
    Conditions drawn from ``self.np_random`` over the envelope (speed, length and mass scales uniform; clearance
    and stiffness log-uniform); ``reset(options={"conditions": {...}})`` sets them explicitly.

    ## Episode End
    After one step: ``terminated=True``, ``truncated=False``.

    ## Arguments
    Those of :class:`SliderCrankClearanceEnv`, with ``envelope`` (``{name: (low, high)}``, any of the five
    conditions; e.g. add ``"stiffness": (5e7, 2e8)`` or ``"length_scale": (0.9, 1.1)``) in place of
    ``randomize``.

    ## Version History
    * v1: the honest observations of ``SliderCrankClearance-v1`` (a condition outside
      ``envelope`` cannot be overridden unless it varies; out-of-envelope conditions flagged in ``info`` and
      warned about). Envelope, spaces, reward and dynamics unchanged.
    * v0 (clearance-env 0.2, deprecated, still registered): first release.
    """

    def __init__(
        self,
        scenario: Scenario | str = "paper",
        *,
        envelope: Mapping[str, tuple[float, float]] | None = None,
        **kwargs: Any,
    ) -> None:
        if "randomize" in kwargs:
            raise ValueError("the contextual environment takes 'envelope', not 'randomize'")
        if envelope is None:
            four_bar = kwargs.get("mechanism") == "four-bar" or isinstance(kwargs.get("mechanism"), FourBar)
            envelope = FOUR_BAR_ENVELOPE if four_bar else CONTEXTUAL_ENVELOPE
        super().__init__(scenario, randomize=dict(envelope), **kwargs)
        if not self.conditions_space.varying:
            raise ValueError(f"envelope = {envelope!r} must give at least one condition a range (low < high)")


class SliderCrankClearanceRefineEnv(_ClearanceDesignEnv):
    """Refine a counterweight over several trials, seeing the last design and how it did.

    ## Description
    The problem of :class:`SliderCrankClearanceEnv` (read its docstring for the physics and the reward),
    posed as a short sequential decision process: each step is one design trial, and the observation
    carries the previous design and its evaluation, so that an agent can refine. The registry id
    ``SliderCrankClearanceRefine-v1`` ends episodes after 8 trials (``TimeLimit``: ``truncated=True``).

    ## Action Space
    ``Box(-1, 1, (3,), float32)``: the design (m, a, b), mapped and clipped as in
    :class:`SliderCrankClearanceEnv`.

    ## Observation Space
    ``Box(-3, 3, (12,), float32)``, a fresh array each call:

    | Num | Observation                                                    | Min | Max |
    |-----|----------------------------------------------------------------|-----|-----|
    | 0-4 | operating conditions, normalized (as SliderCrankClearance-v1)  | -3  | 3   |
    | 5-7 | last design, normalized to the bounds (0 before the first)     | -1  | 1   |
    | 8   | last loss events per revolution, tanh(L / 5)                   | 0   | 1   |
    | 9   | last contact margin M (clipped to [-1, 1])                     | -1  | 1   |
    | 10  | last inertia term, tanh(J / inertia_ref / 10)                  | 0   | 1   |
    | 11  | 1 if the last trial lost contact, -1 if not, 0 before the first | -1 | 1   |

    ## Rewards
    Each step: the reward of :class:`SliderCrankClearanceEnv` for that trial.

    ## Starting State
    As :class:`SliderCrankClearanceEnv`; the previous-trial features start at 0.

    ## Episode End
    Never terminates by itself (``terminated=False``); the registry's time limit truncates it after
    ``max_episode_steps`` (8) trials.

    ## Arguments
    Those of :class:`SliderCrankClearanceEnv`.

    ## Version History
    * v1: the honest observations of ``SliderCrankClearance-v1``; otherwise as v0. (Without
      ``randomize`` the conditions are fixed and the env does not depend on the seed; the sequential tier
      ``SliderCrankClearanceSequential-v1`` hides randomized conditions instead.)
    * v0 (clearance-env 0.2, deprecated, still registered): the defaults, reward and conditions of
      ``SliderCrankClearance-v0`` 0.2; the
      observation carries the contact margin instead of the free-flight fraction.
    * v0 (clearance-env 0.1): first release.
    """

    def __init__(self, scenario: Scenario | str = "paper", **kwargs: Any) -> None:
        super().__init__(scenario, **kwargs)
        self.observation_space = spaces.Box(
            -OBS_LIMIT, OBS_LIMIT, shape=(len(CONDITIONS) + 7,), dtype=np.float32
        )
        self._memory = np.zeros(7)

    def _on_reset(self) -> None:
        self._memory = np.zeros(7)

    def _obs(self) -> np.ndarray:
        obs = np.concatenate([self._condition_features(), self._memory])
        return np.clip(obs, -OBS_LIMIT, OBS_LIMIT).astype(np.float32)

    def step(self, action: np.ndarray) -> tuple[np.ndarray, SupportsFloat, bool, bool, dict[str, Any]]:
        reward, info = self._trial(action)
        x = np.array([info["design"]["m"], info["design"]["a"], info["design"]["b"]])
        self._memory = np.concatenate(
            [
                np.clip(self.problem.bounds.to_unit(x), -1.0, 1.0),
                [
                    np.tanh(info["loss_events_per_rev"] / 5.0),
                    float(np.clip(info["contact_margin"], -1.0, 1.0)),
                    np.tanh(info["objective"] / self.inertia_ref / 10.0),
                    1.0 if info["contact_lost"] else -1.0,
                ],
            ]
        )
        return self._obs(), reward, False, False, info


class SliderCrankClearanceContextualAllEnv(SliderCrankClearanceContextualEnv):
    """Tier (a) of the benchmark: all five operating conditions vary and are observed.

    ## Description
    :class:`SliderCrankClearanceContextualEnv` with the default envelope
    :data:`clearance_env.envs.conditions.FULL_ENVELOPE`: crank speed 80-120 rad/s, clearance 25-100 um, contact
    stiffness 5e7-2e8 N/m (log-uniform), link lengths x0.9-1.1 and link masses x0.8-1.2 (uniform). The policy
    must map a five-dimensional context to a design; fixed designs and rules fitted on speed and clearance alone
    no longer suffice. Registered as ``SliderCrankClearanceContextualAll-v1``.

    ## Action Space
    As :class:`SliderCrankClearanceEnv`.

    ## Observation Space
    ``Box(-3, 3, (5,), float32)``: the five conditions normalized over the envelope, each in [-1, 1] inside it.

    ## Rewards
    As :class:`SliderCrankClearanceEnv`.

    ## Starting State
    Five conditions drawn from ``self.np_random`` over the envelope (one uniform number each, in the order of
    the observation); ``reset(options={"conditions": {...}})`` sets any of them (flagged when outside).

    ## Episode End
    After one step: ``terminated=True``, ``truncated=False``.

    ## Arguments
    Those of :class:`SliderCrankClearanceContextualEnv` (``envelope`` defaults to ``FULL_ENVELOPE``).

    ## Version History
    * v1: first release.
    """

    def __init__(
        self,
        scenario: Scenario | str = "paper",
        *,
        envelope: Mapping[str, tuple[float, float]] | None = None,
        **kwargs: Any,
    ) -> None:
        super().__init__(scenario, envelope=dict(FULL_ENVELOPE if envelope is None else envelope), **kwargs)


# -- deprecated v0 entry points --------------------------------------------------------------------------------
_V0_DOC = """``{id}`` (deprecated; Gymnasium warns when it is made): :class:`{cls}` as released in v0.

    ## Description
    The one difference from v1: ``reset(options={{"conditions": ...}})`` may set a condition that is not
    randomized, and the episode then simulates it while the observation stays 0 (v1 refuses it). Kept so that
    results obtained with v0 reproduce; new work uses ``{new}``.

    ## Version History
    See :class:`{cls}`.
    """


class SliderCrankClearanceV0Env(SliderCrankClearanceEnv):
    __doc__ = _V0_DOC.format(
        id="SliderCrankClearance-v0", cls="SliderCrankClearanceEnv", new="SliderCrankClearance-v1"
    )
    refuse_unobserved = False


class SliderCrankClearanceContextualV0Env(SliderCrankClearanceContextualEnv):
    __doc__ = _V0_DOC.format(
        id="SliderCrankClearanceContextual-v0",
        cls="SliderCrankClearanceContextualEnv",
        new="SliderCrankClearanceContextual-v1",
    )
    refuse_unobserved = False


class SliderCrankClearanceRefineV0Env(SliderCrankClearanceRefineEnv):
    __doc__ = _V0_DOC.format(
        id="SliderCrankClearanceRefine-v0",
        cls="SliderCrankClearanceRefineEnv",
        new="SliderCrankClearanceRefine-v1",
    )
    refuse_unobserved = False

"""Status codes of every compiled integrator of the package and their messages: one table.

The rigid and flexible clearance simulators (:mod:`clearance_env.rigid`, :mod:`clearance_env.flexible`), the
rigid flypast (:mod:`clearance_env.haines.flypast`) and the compliant flypast (:mod:`clearance_env.haines.compliant`)
kernels all return an integer code from :data:`STATUS_TABLE`; one code has one meaning everywhere.

=====  ===================  ========  ===============================================================
code   name                 success   meaning
=====  ===================  ========  ===============================================================
0      ``END``              yes       reached the end of the integration interval
1      ``STEP_BUDGET``      no        accepted-step budget (``max_steps``) exhausted
2      ``STEP_UNDERFLOW``   no        step size underflow: the solution could not be advanced
3      ``NON_FINITE``       no        non-finite state or error estimate
4      ``EVENT_LOG_FULL``   no        transition log (``max_events``) full: chattering contact
5      ``CERTIFIED``        yes       flypast: the minimum over the whole flypast is certified, stopped early
6      ``CONTACT_LOST``     yes       flypast: stopped at the first loss of contact (``stop_at_loss``)
=====  ===================  ========  ===============================================================

What users see does not change with the codes: a simulator's :class:`~clearance_env.simulation.result.
SimulationResult` has ``status`` 0 (success) or -1 (failure) and the entry's :attr:`IntegratorStatus.message`
(naming the options class whose field raises the budget); a flypast run reports the entry's
:attr:`IntegratorStatus.label` (``"end"``, ``"certified"``, ...) as its ``status`` string.
"""

from __future__ import annotations

from dataclasses import dataclass

__all__ = [
    "CERTIFIED",
    "CONTACT_LOST",
    "END",
    "EVENT_LOG_FULL",
    "NON_FINITE",
    "STATUS_MESSAGES",
    "STATUS_TABLE",
    "STEP_BUDGET",
    "STEP_UNDERFLOW",
    "IntegratorStatus",
    "status_label",
    "status_message",
    "status_success",
]

END = 0
STEP_BUDGET = 1
STEP_UNDERFLOW = 2
NON_FINITE = 3
EVENT_LOG_FULL = 4
CERTIFIED = 5
CONTACT_LOST = 6


@dataclass(frozen=True)
class IntegratorStatus:
    """One status code of the compiled integrators."""

    code: int
    name: str
    success: bool
    """True when the run's numbers are valid (it ended, or stopped early by design)."""
    label: str
    """Short form: the ``status`` string of the flypast runs."""
    message: str
    """Sentence: the ``message`` of a simulation result (``{options}``: the options class)."""


STATUS_TABLE: dict[int, IntegratorStatus] = {
    s.code: s
    for s in (
        IntegratorStatus(
            END, "END", True, "end", "The solver successfully reached the end of the integration interval."
        ),
        IntegratorStatus(
            STEP_BUDGET,
            "STEP_BUDGET",
            False,
            "maximum number of steps reached",
            "Accepted-step budget ({options}.max_steps) exhausted.",
        ),
        IntegratorStatus(
            STEP_UNDERFLOW,
            "STEP_UNDERFLOW",
            False,
            "step size underflow",
            "Step size underflow: the solution could not be advanced.",
        ),
        IntegratorStatus(
            NON_FINITE,
            "NON_FINITE",
            False,
            "non-finite state",
            "Non-finite state or error estimate: the motion diverged or left the mechanism's reach (forces far "
            "beyond the contact's range, e.g. a crank speed or stiffness outside the model's scope).",
        ),
        IntegratorStatus(
            EVENT_LOG_FULL,
            "EVENT_LOG_FULL",
            False,
            "transition log full",
            "Transition log full ({options}.max_events): chattering contact.",
        ),
        IntegratorStatus(
            CERTIFIED,
            "CERTIFIED",
            True,
            "certified",
            "The minimum over the whole flypast is certified by the free-flight bound: stopped early.",
        ),
        IntegratorStatus(
            CONTACT_LOST,
            "CONTACT_LOST",
            True,
            "contact lost (stopped at the first loss of contact)",
            "Contact was lost: the integration stopped at the first loss, as asked (stop_at_loss).",
        ),
    )
}
"""Every status code, by code."""

STATUS_MESSAGES = {code: s.message for code, s in STATUS_TABLE.items()}
"""``code -> message`` (the messages of :data:`STATUS_TABLE`)."""


def status_message(status: int, options_name: str) -> str:
    """The message of a compiled integrator's status code, naming the options class ``options_name``."""
    return STATUS_TABLE[int(status)].message.format(options=options_name)


def status_label(status: int) -> str:
    """The short form of a status code (``"status N"`` for a code outside the table)."""
    entry = STATUS_TABLE.get(int(status))
    return entry.label if entry is not None else f"status {status}"


def status_success(status: int) -> bool:
    """Whether a run that returned ``status`` has valid numbers (False for a code outside the table)."""
    entry = STATUS_TABLE.get(int(status))
    return entry is not None and entry.success

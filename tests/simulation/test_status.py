"""One table of status codes for every compiled integrator: distinct meanings, each integrator reports its
failures and early stops through it, and docs/outputs.md states the same table."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from clearance_env.simulation import status as st

ROOT = Path(__file__).resolve().parents[2]


def test_codes_names_labels_and_messages_are_distinct() -> None:
    table = st.STATUS_TABLE
    assert sorted(table) == list(range(len(table)))
    for field in ("name", "label", "message"):
        values = [getattr(s, field) for s in table.values()]
        assert len(set(values)) == len(values), field
    for s in table.values():
        assert getattr(st, s.name) == s.code
    assert {s.code for s in table.values() if s.success} == {st.END, st.CERTIFIED, st.CONTACT_LOST}
    assert st.status_label(99) == "status 99" and not st.status_success(99) and not st.status_success(-1)
    assert (
        st.status_message(st.STEP_BUDGET, "FooOptions")
        == "Accepted-step budget (FooOptions.max_steps) exhausted."
    )


def test_the_docs_state_the_table() -> None:
    text = (ROOT / "docs" / "outputs.md").read_text()
    rows = re.findall(r"^\| (\d+) \| `(\w+)` \| (yes|no) \| `([^`]+)` \|", text, flags=re.M)
    assert rows, "status table missing from docs/outputs.md"
    documented = {int(c): (n, ok == "yes", label) for c, n, ok, label in rows}
    assert documented == {s.code: (s.name, s.success, s.label) for s in st.STATUS_TABLE.values()}


def test_the_flypast_runs_report_through_the_table() -> None:
    from clearance_env.haines.compliant import CompliantSettings, compliant_indicator
    from clearance_env.haines.flypast import FlypastSettings, min_normal_force

    table = st.STATUS_TABLE
    tiny = min_normal_force(1.0, 180.0, 0.95, FlypastSettings(max_steps=100))
    assert tiny.status == table[st.STEP_BUDGET].label and not tiny.success
    lost = min_normal_force(0.3, 60.0, 0.8, stop_at_loss=True)
    assert lost.status == table[st.CONTACT_LOST].label and lost.success and lost.min_normal_force <= 0.0
    kept = min_normal_force(3.0, 60.0, 0.3)
    assert kept.status in (table[st.END].label, table[st.CERTIFIED].label) and kept.success
    tiny_c = compliant_indicator(1.0, 60.0, 0.9, 50.0, CompliantSettings(max_steps=100))
    assert tiny_c.status == table[st.STEP_BUDGET].label and not tiny_c.success
    lost_c = compliant_indicator(0.3, 60.0, 0.8, 50.0, stop_at_loss=True)
    assert lost_c.status == table[st.CONTACT_LOST].label and lost_c.success


@pytest.mark.parametrize("model", ["rigid", "flexible"])
def test_the_simulators_report_through_the_table(model: str) -> None:
    from clearance_env.params import preset
    from clearance_env.simulation.registry import get_simulator

    sim = get_simulator(model)
    options = sim.options_class()(max_steps=50)
    res = sim.simulate(preset("paper"), revolutions=1.5, transient_revolutions=0.5, options=options)
    assert res.status == -1 and not res.success
    assert res.message == st.status_message(st.STEP_BUDGET, type(options).__name__)

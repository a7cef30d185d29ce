"""Record the flypast tables of the reference designs, bit for bit, for the regression test.

``python -m tests.haines.record_flypast_regression COMMIT`` writes ``tests/haines/data/flypast_tables.json``:
every flypast of every case of :data:`CASES` (single and batched search), its chart placement, and the
quasi-static start state of the simulated flypast, as ``float.hex`` strings, with the commit they came from.
Run it only to record a new reference on purpose (the test then compares against that commit's numbers).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from clearance_env.haines.flypast_simulation import quasi_static_state
from clearance_env.haines.hparams import haines_parameters, haines_parameters_batch
from clearance_env.params import REFERENCE_DESIGNS, Scenario, preset

PATH = Path(__file__).with_name("data") / "flypast_tables.json"
FIELDS = ("crank_angle", "Ru", "Rdot_v", "M0", "h1", "h2", "h3", "time_scale", "force_scale")
FIELDS += ("h1_threshold", "margin", "physical_margin")


def cases() -> dict[str, Scenario]:
    """The four reference designs at the preset conditions, and margin-1.0 at other speeds and clearances."""
    base = preset("paper")
    out = {name: base.with_design(cw.mass, cw.a, cw.b) for name, cw in REFERENCE_DESIGNS.items()}
    m1 = out["margin-1.0"]
    out["margin-1.0, 150 rad/s"] = m1.with_omega(150.0)
    out["margin-1.0, e = 300 um"] = m1.with_clearance(3e-4)
    out["margin-1.4, 80 rad/s, e = 100 um"] = out["margin-1.4"].with_omega(80.0).with_clearance(1e-4)
    return out


def flypast_values(fp) -> list[float]:  # type: ignore[no-untyped-def]
    """The recorded numbers of one flypast, in order: FIELDS, u, v, M11, M12, M22."""
    m = fp.generalized_inertia
    return [float(getattr(fp, f)) for f in FIELDS] + [*fp.u, *fp.v, m[0, 0], m[0, 1], m[1, 1]]


def record() -> dict[str, object]:
    scs = cases()
    batch = haines_parameters_batch(list(scs.values()))
    out: dict[str, object] = {}
    for (name, sc), hb in zip(scs.items(), batch, strict=True):
        ha = haines_parameters(sc)
        t0 = ha.critical_flypast.crank_angle / sc.omega - 15.0 * ha.critical_flypast.time_scale
        out[name] = {
            "critical": ha.critical,
            "single": [[float(v).hex() for v in flypast_values(f)] for f in ha.flypasts],
            "batch": [[float(v).hex() for v in flypast_values(f)] for f in hb.flypasts],
            "quasi_static_t": float(t0).hex(),
            "quasi_static_state": [float(v).hex() for v in np.asarray(quasi_static_state(sc, t0))],
        }
    return out


if __name__ == "__main__":
    commit = sys.argv[1]
    data = {"source_commit": commit, "fields": [*FIELDS, "u_x", "u_y", "v_x", "v_y", "M11", "M12", "M22"]}
    data["cases"] = record()
    PATH.write_text(json.dumps(data, indent=1) + "\n")
    print(f"wrote {PATH}")

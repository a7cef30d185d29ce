"""Re-judging part D of a written comparison report: a row keeps the status an earlier re-judge gave it."""

import json
import shutil
from pathlib import Path

from baselines.robust import rejudge

REPORT = Path(__file__).resolve().parents[2] / "results" / "comparison_full.json"


def test_rows_not_run_now_keep_their_earlier_status(tmp_path: Path) -> None:
    path = tmp_path / "comparison_full.json"
    shutil.copy(REPORT, path)
    report = json.loads(path.read_text())
    rows = report["D"]["rows"]
    rows[0]["rejudged"] = False  # as if never judged by this verification
    rows[1]["rejudged"] = True
    path.write_text(json.dumps(report))
    rejudge(path, only=("no row has this label",))  # runs nothing, rewrites part D
    after = json.loads(path.read_text())["D"]["rows"]
    assert [r["method"] for r in after] == [r["method"] for r in rows]
    assert after[0]["rejudged"] is False and after[1]["rejudged"] is True
    assert [r["passed"] for r in after] == [r["passed"] for r in rows]
    md = (tmp_path / "comparison_full.md").read_text()
    line = {
        r["method"]: next(x for x in md.splitlines() if x.startswith(f"| {r['method']} |")) for r in after
    }
    assert "old verification" in line[after[0]["method"]]
    assert "old verification" not in line[after[1]["method"]]

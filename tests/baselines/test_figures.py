"""The comparison figure names every mark in a legend and keeps every text inside the figure."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from baselines.compare import main
from baselines.figures import draw_comparison

RESULTS = Path(__file__).resolve().parents[2] / "results"


@pytest.mark.parametrize("budget", ["quick", "full"])
def test_every_design_and_line_is_in_a_legend_inside_the_figure(budget: str) -> None:
    """Panel B names each design of the first seed once; panel C names each fixed design and the per-condition
    bound drawn as a horizontal line (they were unlabelled dotted lines); no text leaves the figure (a design's
    label ran off the axes)."""
    import matplotlib.pyplot as plt

    report = json.loads((RESULTS / f"comparison_{budget}.json").read_text())
    fig = draw_comparison(report)
    try:
        _, ax2, ax3 = fig.axes[:3]
        names = [t.get_text() for t in ax2.get_legend().get_texts()]
        methods = [
            r["method"]
            for r in report["B"]
            if r["seed"] == report["seed"] and r["judged"]["rigid_min_force"] is not None
        ]
        assert sorted(n.rsplit(" (", 1)[0] for n in names if not n.startswith("target")) == sorted(methods)
        lines = [t.get_text().rsplit(":", 1)[0] for t in ax3.get_legend().get_texts()]
        fixed = [r["method"] for row in report["C"] for r in row.get("rows", [])]
        bound = [
            r["method"]
            for r in report["C"]
            if not r.get("curve") and not r.get("rows") and "mean_reward" in r
        ]
        assert fixed and bound and set(fixed + bound) <= set(lines)
        fig.canvas.draw()
        box = fig.bbox
        renderer = fig.canvas.get_renderer()
        for ax in fig.axes:
            for artist in [*ax.texts, ax.get_legend()]:
                if artist is None:
                    continue
                e = artist.get_window_extent(renderer)
                assert box.x0 - 1 <= e.x0 and e.x1 <= box.x1 + 1 and box.y0 - 1 <= e.y0 and e.y1 <= box.y1 + 1
    finally:
        plt.close(fig)


def test_replot_redraws_from_the_json_and_refuses_a_missing_one(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    (tmp_path / "comparison_quick.json").write_text((RESULTS / "comparison_quick.json").read_text())
    assert main(["--budget", "quick", "--replot", "--out", str(tmp_path)]) == 0
    assert (tmp_path / "comparison_quick.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not (tmp_path / "comparison_quick.md").exists()  # nothing else is written
    with pytest.raises(SystemExit) as exc:
        main(["--budget", "full", "--replot", "--out", str(tmp_path)])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert "comparison_full.json" in err[-1]

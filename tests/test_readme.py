"""README's commands are the ones CI runs."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command() -> None:
    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)\n```", readme, flags=re.S)
    test_cmd = next(b for b in blocks if b.endswith("python -m pytest"))
    ci_lines = [ln for ln in (ROOT / ".ci" / "run").read_text().splitlines() if not ln.startswith("#")]
    assert test_cmd in ci_lines
    assert "torch==2.13.0" in test_cmd.split("&&")[1]


def _python_blocks() -> list[str]:
    return re.findall(r"```python\n(.*?)\n```", (ROOT / "README.md").read_text(), flags=re.S)


def test_readme_physics_example_runs_and_says_what_it_prints(capsys) -> None:
    code = _python_blocks()[0]
    exec(compile(code, "README.md", "exec"), {})
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == "flypast 299.5 deg: h1=3.273 h2=-176.7 h3=0.463, chart margin +0.585"
    assert lines[1].startswith("5.0 (308.9") and lines[2] == "False"

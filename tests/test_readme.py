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


def test_readme_linkage_example_runs_and_says_what_it_prints(capsys) -> None:
    """The four-bar block: its printed lines are the ones written under it as comments."""
    code = next(b for b in _python_blocks() if "FourBar()" in b)
    expected = [ln[2:] for ln in code.splitlines() if ln.startswith("# ")]
    exec(compile(code, "README.md", "exec"), {})
    assert capsys.readouterr().out.splitlines() == expected


def test_readme_training_example_runs_and_says_what_it_prints(capsys) -> None:
    """The "train an agent" block: SAC on the contextual environment, then one deterministic design."""
    code = next(b for b in _python_blocks() if "SAC(" in b)
    exec(compile(code, "README.md", "exec"), {})
    assert capsys.readouterr().out.splitlines()[-1] == "True"


def test_readme_commands_name_existing_subcommands_and_files() -> None:
    """Every ``clearance-env`` line of README's command block parses (``--help`` of its subcommand lists
    each option it uses) and every repository file it names exists."""
    import shlex

    from clearance_env.cli import build_parser

    readme = (ROOT / "README.md").read_text()
    lines = [
        ln.split("#")[0].strip()
        for b in re.findall(r"```bash\n(.*?)\n```", readme, flags=re.S)
        for ln in b.splitlines()
    ]
    lines = [ln for ln in lines if ln.startswith("clearance-env ")]
    assert len(lines) >= 8
    parser = build_parser()
    for ln in lines:
        argv = shlex.split(ln)[1:]
        ns = parser.parse_args(argv)  # exits (fails the test) on an unknown option or a bad value
        assert ns is not None
    for path in ("examples/paper.toml", "hyperparams/sac.yml"):
        assert (ROOT / path).exists()


def test_readme_examples_write_outside_the_checkout() -> None:
    """Following README leaves the checkout clean: every output of the example commands (``--out``,
    ``--plot``, ``--csv``, ``-f`` and shell redirections) is an absolute path under ``/tmp/clearance-demo``,
    which the block creates first."""
    import shlex

    readme = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```bash\n(.*?)\n```", readme, flags=re.S)
    examples = next(b for b in blocks if "clearance-env simulate" in b)
    assert examples.splitlines()[0] == "mkdir -p /tmp/clearance-demo"
    zoo = next(b for b in blocks if "rl_zoo3.train" in b)
    outputs = []
    for line in [*examples.splitlines(), *zoo.splitlines()]:
        words = shlex.split(line, comments=True)
        for k, word in enumerate(words[:-1]):
            if word in ("--out", "--plot", "--csv", "-f", ">", ">>"):
                outputs.append(words[k + 1])
        outputs += [w.split(">", 1)[1] for w in words if w.startswith(">") and len(w) > 2]
    assert len(outputs) >= 7
    for path in outputs:
        assert path.startswith("/tmp/clearance-demo/"), path

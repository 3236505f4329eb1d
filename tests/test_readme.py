"""The README's Python examples run as written."""

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def python_blocks():
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_readme_has_python_examples():
    assert len(python_blocks()) >= 1


def test_readme_python_examples_run(capsys, monkeypatch):
    # The examples run "from the project root", where `import generated.lwr3` works.
    monkeypatch.syspath_prepend(str(README.parent))
    monkeypatch.chdir(README.parent)
    for block in python_blocks():
        exec(compile(block, str(README), "exec"), {})
    assert "(1000, 7)" in capsys.readouterr().out


def _shell_blocks():
    return re.findall(r"```sh\n(.*?)```", README.read_text(), flags=re.S)


def test_the_first_set_up_command_installs_into_a_virtual_environment():
    # Issue 13, item 3: no global pip install (Debian's python refuses it), one command, the main job.
    first = _shell_blocks()[0].strip()
    assert first.startswith("python3 -m venv .venv && .venv/bin/pip install ")
    assert first.endswith(" && .venv/bin/symne verify --dof 7") and "\n" not in first
    assert "python3 -m pip" not in README.read_text()


def test_the_readme_test_command_is_the_one_ci_runs():
    test_command = _shell_blocks()[1].strip()
    ci = (README.parent / ".ci" / "run").read_text().splitlines()
    assert "pytest" in test_command and test_command in ci

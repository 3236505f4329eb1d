"""SYMNE_STRICT_SKIPS=1 (set by .ci/run) turns every skip into a failure, so CI cannot pass by skipping."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

CONFTEST = Path(__file__).with_name("conftest.py")

SKIPPING = """
import pytest

def test_needs_a_compiler():
    pytest.skip("no C compiler")
"""

MODULE_SKIP = """
import pytest
pytest.importorskip("no_such_module_for_symne_tests")

def test_never_runs():
    assert False
"""


@pytest.mark.parametrize("body", [SKIPPING, MODULE_SKIP], ids=["test skip", "module skip"])
@pytest.mark.parametrize("strict", [False, True])
def test_strict_flag_turns_skips_into_failures(tmp_path, body, strict):
    shutil.copy(CONFTEST, tmp_path / "conftest.py")
    (tmp_path / "test_case.py").write_text(body)
    env = {k: v for k, v in os.environ.items() if k != "SYMNE_STRICT_SKIPS"}
    if strict:
        env["SYMNE_STRICT_SKIPS"] = "1"
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env=env,
    )
    if strict:
        assert result.returncode != 0, result.stdout
        assert "SYMNE_STRICT_SKIPS=1 turns this skip into a failure" in result.stdout
    else:  # 5: pytest's "no tests ran" when the only module is skipped
        assert result.returncode in (0, 5), result.stdout
        assert "1 skipped" in result.stdout

"""Files symne writes get the mode the user's umask asks for, like any file the user creates.

They are written to a temporary file (``mkstemp``: mode 0600) and renamed into
place; the mode must be set before the rename (issue 13, item 8).
"""

from __future__ import annotations

import os
import stat

import pytest

from symne.cli import main


@pytest.fixture(params=[0o022, 0o077])
def umask(request):
    old = os.umask(request.param)
    try:
        yield request.param
    finally:
        os.umask(old)


def _mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_simulate_plot_honours_the_umask(tmp_path, umask, capsys):
    pytest.importorskip("matplotlib")
    png = tmp_path / "run.png"
    argv = ["simulate", "planar2r", "--backend", "library", "--duration", "0.2", "--plot", str(png)]
    assert main(argv) == 0
    assert _mode(png) == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["run.png"]  # no temporary file left


def test_verify_certificates_honour_the_umask(tmp_path, umask, capsys):
    folder = tmp_path / "certs"
    assert main(["verify", "--dof", "2", "--variants", "0000,0001", "--certificates", str(folder)]) == 0
    (cert,) = folder.iterdir()
    assert cert.name == "certificate-0000.json"
    assert _mode(cert) == 0o666 & ~umask


def test_bench_json_honours_the_umask(tmp_path, umask, capsys):
    js = tmp_path / "b.json"
    argv = ["bench", "--dof", "2", "--repeat", "1", "--min-time", "0.0001", "--no-libraries", "-q"]
    argv += ["--closed-form-max-dof", "0", "--generated-max-dof", "0", "--json", str(js)]
    assert main(argv) == 0
    assert _mode(js) == 0o666 & ~umask


def test_codegen_package_folder_honours_the_umask(tmp_path, umask, capsys):
    pytest.importorskip("symengine")
    out = tmp_path / "pkg"
    assert main(["codegen", "planar2r", "--out", str(out), "--target", "numpy", "-q"]) == 0
    assert _mode(out) == 0o777 & ~umask
    assert _mode(out / "numpy_backend.py") == 0o666 & ~umask

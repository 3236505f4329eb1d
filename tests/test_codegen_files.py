"""A generated package on disk: checked from any folder, and never replaced over the user's own files."""

from __future__ import annotations

import pytest

from symne import load_robot
from symne.codegen import OutputError, generate_package
from symne.codegen.check import generated_with, main, regenerate_command
from symne.loaders import dump_robot

pytest.importorskip("symengine")


@pytest.fixture
def project(tmp_path, monkeypatch):
    """A project folder with a robot file, and a package generated from it with relative paths."""
    (tmp_path / "robots").mkdir()
    (tmp_path / "robots" / "arm.toml").write_text(dump_robot(load_robot("planar2r")))
    monkeypatch.chdir(tmp_path)
    generate_package("robots/arm.toml", "gen/arm", targets="numpy")
    return tmp_path


def test_the_robot_file_is_recorded_relative_to_the_package(project):
    assert generated_with(project / "gen" / "arm")["robot"] == "../../robots/arm.toml"


def test_check_finds_the_robot_from_another_folder(project, monkeypatch, capsys):
    assert main(["gen/arm"]) == 0
    elsewhere = project / "somewhere" / "else"
    elsewhere.mkdir(parents=True)
    monkeypatch.chdir(elsewhere)
    assert main(["../../gen/arm"]) == 0
    assert main([str(project / "gen")]) == 0
    out = capsys.readouterr().out
    assert out.count("up to date") == 3 and "out of date" not in out


def test_a_stale_package_names_a_command_that_works_from_here(project, monkeypatch, capsys):
    robot = project / "robots" / "arm.toml"
    robot.write_text(robot.read_text().replace("mass = 1.0", "mass = 1.5", 1))
    monkeypatch.chdir(project / "robots")
    assert main(["../gen/arm"]) == 1
    assert "regenerate with: symne codegen ../robots/arm.toml --out ../gen/arm" in capsys.readouterr().out
    assert regenerate_command(project / "gen" / "arm").split()[2] == str(robot)


def test_regenerating_refuses_to_delete_files_the_user_added(project):
    package = project / "gen" / "arm"
    (package / "notes.txt").write_text("my notes")
    (package / "tuning").mkdir()
    (package / "tuning" / "gains.py").write_text("KP = 3.0\n")
    with pytest.raises(OutputError, match=r"symne did not write \(notes.txt, tuning/gains.py\)"):
        generate_package("robots/arm.toml", "gen/arm", targets="numpy")
    assert (package / "notes.txt").read_text() == "my notes"
    assert (package / "tuning" / "gains.py").exists()


def test_build_products_do_not_block_a_regeneration(project):
    package = project / "gen" / "arm"
    (package / "__pycache__").mkdir(exist_ok=True)
    (package / "__pycache__" / "numpy_backend.cpython-311.pyc").write_bytes(b"\0")
    (package / "_arm_cffi.cpython-311-x86_64-linux-gnu.so").write_bytes(b"\0")
    generate_package("robots/arm.toml", "gen/arm", targets="numpy")
    assert not (package / "__pycache__").exists()
    assert generated_with(package)["targets"] == ("numpy",)

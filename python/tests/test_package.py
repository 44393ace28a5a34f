"""What the installed package carries and does outside the clone: the
exports as functions (the command's checks and files), the three-joint
leg, the SBML runner as a module, the `stickleg` command, and every Python
example of README.md and docs/ run from an empty folder."""
import glob
import os
import re
import subprocess
import sys

import pytest

import stickleg

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
FORWARD = os.path.join(ROOT, "models", "forward.json")


def python_examples():
    """(file, number, code) of every ```python block of README.md and docs/."""
    found = []
    for path in [os.path.join(ROOT, "README.md"), *sorted(glob.glob(os.path.join(ROOT, "docs", "*.md")))]:
        with open(path, encoding="utf-8") as f:
            blocks = re.findall(r"^```python\n(.*?)^```$", f.read(), flags=re.S | re.M)
        found += [(os.path.relpath(path, ROOT), i + 1, code) for i, code in enumerate(blocks)]
    return found


def test_there_are_python_examples_to_run():
    assert any(f == "README.md" for f, _, _ in python_examples())


@pytest.mark.parametrize("where,number,code", python_examples(), ids=lambda v: str(v)[:30])
def test_every_python_example_of_the_docs_runs_from_an_empty_folder(where, number, code, tmp_path):
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, f"{where}, Python example {number}:\n{done.stderr}"


def test_export_sbml_writes_the_files_the_command_writes(binary, tmp_path):
    stickleg.export_sbml(FORWARD, tmp_path / "py.xml", omex=tmp_path / "py.omex", t_end_ms=2000)
    subprocess.run([binary, "export", "sbml", FORWARD, "--out", str(tmp_path / "cli.xml"),
                    "--omex", str(tmp_path / "cli.omex"), "--t-end-ms", "2000"], check=True)
    for ext in ["xml", "omex"]:
        assert (tmp_path / f"py.{ext}").read_bytes() == (tmp_path / f"cli.{ext}").read_bytes(), ext
    # A shipped scenario, from memory, gives the same SBML.
    stickleg.export_sbml(stickleg.scenario("forward"), tmp_path / "shipped.xml")
    assert (tmp_path / "shipped.xml").read_bytes() == (tmp_path / "py.xml").read_bytes()


def test_export_sbml_refuses_bad_arguments_by_name_before_writing(tmp_path):
    for kwargs, needle in [
        ({}, "out: give a file, or omex"),
        ({"out": tmp_path / "a.xml", "rtol": -1.0}, "rtol"),
        ({"out": tmp_path / "a.xml", "dt_ms": 0.0}, "dt_ms"),
        ({"out": tmp_path / "a.xml", "omex": tmp_path / "a.xml"}, "omex"),
        ({"out": FORWARD}, "out"),
        ({"out": tmp_path / "a.xml", "t_end_ms": 1e12}, "t_end_ms"),
    ]:
        with pytest.raises(ValueError, match=needle):
            stickleg.export_sbml(FORWARD, **kwargs)
    assert os.listdir(tmp_path) == []


def test_export_neuron_writes_the_folder_the_command_writes(binary, tmp_path):
    stickleg.export_neuron(FORWARD, tmp_path / "py")
    subprocess.run([binary, "export", "neuron", FORWARD, "--out", str(tmp_path / "cli")], check=True)
    names = sorted(os.listdir(tmp_path / "cli"))
    assert sorted(os.listdir(tmp_path / "py")) == names and "build.py" in names
    for name in names:
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    # A run folder is another kind: refused, and kept, unless asked.
    run = tmp_path / "run"
    stickleg.run(FORWARD, t_end_ms=100, out=run)
    with pytest.raises(ValueError, match="replace_other_kind=True"):
        stickleg.export_neuron(FORWARD, run)
    assert (run / "run.json").is_file()


def test_the_package_carries_the_three_joint_leg():
    folder = os.path.join(stickleg.models_dir(), "extensions")
    assert sorted(os.listdir(folder)) == sorted(os.listdir(os.path.join(ROOT, "models", "extensions")))
    for name in os.listdir(folder):
        with open(os.path.join(folder, name), "rb") as a, open(os.path.join(ROOT, "models", "extensions", name), "rb") as b:
            assert a.read() == b.read(), name
    r = stickleg.run(os.path.join(folder, "fti_forward.json"), t_end_ms=50)
    assert "gamma_deg" in r.trace


def test_the_sbml_runner_is_a_module_of_the_package(tmp_path):
    done = subprocess.run([sys.executable, "-m", "stickleg.sbml_run", "--help"], cwd=tmp_path,
                          capture_output=True, text=True)
    assert done.returncode == 0 and "--simulator" in done.stdout, done.stderr


def test_the_command_of_a_source_install_says_where_the_program_is(tmp_path):
    """`pip install ./python` carries no program (the wheel does): the
    console script says so, or runs the bundled one when there is one."""
    from stickleg import _cli
    done = subprocess.run([sys.executable, "-m", "stickleg._cli", "--version"], cwd=tmp_path,
                          capture_output=True, text=True)
    if os.access(_cli.binary(), os.X_OK):
        assert done.returncode == 0 and "stickleg" in done.stdout
    else:
        assert done.returncode != 0 and "no command-line program" in done.stderr

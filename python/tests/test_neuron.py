"""`stickleg export neuron` checked in NEURON itself: the exported
mechanisms compile with nrnivmodl, and build.py's run in NEURON's global
CVODE at 1e-10 (condition_order 2) agrees with stickleg at 1e-10, judged
by `stickleg compare`."""
import json
import os
import shutil
import subprocess
import sys

import pytest

from external import (CASES, FTI, MODELS, ONSET_TOL_MS, judge, onset_count, reference, scenario_with_model, stickleg,
                      stronger_in2_to_mn_ret, variant)

NRNIVMODL = os.path.join(os.path.dirname(sys.executable), "nrnivmodl")


def export(binary, folder, scenario, *extra):
    """The scenario exported to `folder` and its mechanisms compiled there."""
    stickleg(binary, "export", "neuron", scenario, "--out", str(folder), *extra)
    out = subprocess.run([NRNIVMODL], cwd=folder, capture_output=True, text=True)
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    return folder


def build(folder, out, *args):
    """build.py run from the exported folder, as its README says."""
    return subprocess.run([sys.executable, "build.py", "--out", str(out), *args], cwd=folder,
                          capture_output=True, text=True)


def run(folder, out, t_end):
    done = build(folder, out, "--t-end-ms", str(t_end))
    assert done.returncode == 0, done.stdout + done.stderr
    return str(out)


def test_the_mechanisms_compile_and_name_every_kind(binary, tmp_path):
    folder = export(binary, tmp_path / "forward", os.path.join(MODELS, "forward.json"))
    mods = sorted(f for f in os.listdir(folder) if f.endswith(".mod"))
    assert mods == ["stickleg_cpg.mod", "stickleg_drive.mod", "stickleg_gated_synapse.mod",
                    "stickleg_interneuron.mod", "stickleg_leg.mod", "stickleg_motoneuron.mod",
                    "stickleg_switched_drive.mod", "stickleg_synapse.mod"]
    with open(folder / "model.json", encoding="utf-8") as f:
        spec = json.load(f)
    assert len(spec["neurons"]) == 18 and len(spec["onsets"]) == 4
    # nrnivmodl built the library NEURON loads.
    assert any(os.path.isfile(os.path.join(folder, d, ".libs", "libnrnmech.so"))
               or os.path.isfile(os.path.join(folder, d, "libnrnmech.so"))
               for d in os.listdir(folder) if os.path.isdir(os.path.join(folder, d)))


@pytest.mark.parametrize("name,t_end,onsets", CASES)
def test_neuron_reproduces_stickleg_onset_by_onset(binary, tmp_path, references, name, t_end, onsets):
    folder = export(binary, tmp_path / name, os.path.join(MODELS, f"{name}.json"))
    other = run(folder, tmp_path / "neuron", t_end)
    spikes, trace = judge(binary, references[name], other)
    assert onset_count(other) == onset_count(references[name]) == onsets
    print("neuron", name, json.dumps(spikes)[:400], json.dumps(trace)[:400])


def test_a_mutated_model_is_followed_by_the_export(binary, tmp_path, references):
    model = variant(tmp_path, stronger_in2_to_mn_ret)
    scenario = scenario_with_model(tmp_path, "forward", model)
    folder = export(binary, tmp_path / "variant", os.path.join(MODELS, "forward.json"), "--model", model)
    with open(folder / "model.json", encoding="utf-8") as f:
        exported = json.load(f)
    with open(model, encoding="utf-8") as f:
        mutated = json.load(f)
    g = [s["parameters"]["g"] for s in exported["synapses"] if (s["pre"], s["post"]) == ("IN2", "MN_ret")]
    assert g == [c["g"]["value"] for c in mutated["connections"] if (c["pre"], c["post"]) == ("IN2", "MN_ret")]
    ref = reference(binary, tmp_path, scenario, 1000.0)
    other = run(folder, tmp_path / "neuron", 1000.0)
    judge(binary, ref, other)
    # And the change matters: the unmutated reference's onsets differ.
    out = stickleg(binary, "compare", f"{references['forward']}/spikes.csv", f"{other}/spikes.csv",
                   "--onset-tol-ms", str(ONSET_TOL_MS), check=False)
    assert out.returncode == 1, out.stdout


def test_build_py_refuses_bad_arguments_and_uncompiled_mechanisms(binary, tmp_path):
    folder = tmp_path / "plain"
    stickleg(binary, "export", "neuron", os.path.join(MODELS, "forward.json"), "--out", str(folder))
    # Not compiled yet: a clear error, exit 2, nothing written.
    done = build(folder, tmp_path / "out", "--t-end-ms", "10")
    assert done.returncode == 2 and "run `nrnivmodl`" in done.stderr, done.stderr
    assert not (tmp_path / "out").exists()
    shutil.rmtree(folder)
    export(binary, folder, os.path.join(MODELS, "forward.json"))
    for args, flag in [(["--rtol", "0"], "--rtol"), (["--t-end-ms", "-5"], "--t-end-ms"),
                       (["--dt-ms", "nan"], "--dt-ms")]:
        done = build(folder, tmp_path / "out", *args)
        assert done.returncode == 2 and flag in done.stderr, (args, done.stderr)
    assert not (tmp_path / "out").exists()
    # A short run writes both files, in stickleg's formats.
    other = run(folder, tmp_path / "out", 50.0)
    with open(os.path.join(other, "trace.csv"), encoding="utf-8") as f:
        assert f.readline() == "# format stickleg-trace/1\n"
        assert f.readline().startswith("t_ms,alpha_deg,beta_deg,C1.V,C1.h,")
    assert sorted(os.listdir(other)) == ["spikes.csv", "trace.csv"]
    # An end between output times is the last row.
    other = run(folder, tmp_path / "end", 1.2)
    with open(os.path.join(other, "trace.csv"), encoding="utf-8") as f:
        times = [line.split(",")[0] for line in f.readlines()[2:]]
    assert times == ["0.0", "0.5", "1.0", "1.2"]


def test_a_bare_model_file_starts_at_rest_and_agrees(binary, tmp_path):
    leg = os.path.join(MODELS, "leg.json")
    folder = export(binary, tmp_path / "bare", leg)
    with open(folder / "model.json", encoding="utf-8") as f:
        first = json.load(f)["neurons"][0]
    # At rest: V at the leak reversal, the gates at their steady state there.
    assert first["states"][0]["start"] == first["parameters"]["E_L"]
    ref = reference(binary, tmp_path, leg, 300.0)
    judge(binary, ref, run(folder, tmp_path / "neuron", 300.0))


def test_the_three_joint_leg_s_export_agrees_onset_by_onset(binary, tmp_path):
    """The FTi extension's export in NEURON: the third joint's angle and its
    motoneurons' onsets as stickleg's."""
    ref = reference(binary, tmp_path, FTI, 1500.0)
    other = run(export(binary, tmp_path / "fti", FTI), tmp_path / "neuron", 1500.0)
    judge(binary, ref, other, angles="alpha_deg,beta_deg,gamma_deg")
    with open(os.path.join(other, "spikes.csv"), encoding="utf-8") as f:
        names = [line.split(",")[0] for line in f if line.startswith("MN_")]
    assert names.count("MN_flx") > 100 and names.count("MN_ext") > 100


def test_a_three_leg_body_s_export_agrees_in_neuron_onset_by_onset(binary, tmp_path):
    """tests/fixtures/bodies/three_weak_pathways_forward.json in NEURON: the merged
    network with the central pathway as a synapse and the sensory pathways
    as drives whose levels the leg mechanism switches; every onset of the
    twelve motoneurons within 1e-3 ms, every angle within 1e-3 deg and every
    sensor's switches as stickleg's over 1500 ms."""
    from external import THREE_LEGS
    ref = reference(binary, tmp_path, THREE_LEGS, 1500.0)
    other = run(export(binary, tmp_path / "body", THREE_LEGS), tmp_path / "neuron", 1500.0)
    judge(binary, ref, other, angles="*.alpha_deg,*.beta_deg",
          sensors="*.trigger,hind_contact_to_middle,middle_retracted_to_hind")
    with open(os.path.join(other, "spikes.csv"), encoding="utf-8") as f:
        names = [line.split(",")[0] for line in f if ".MN_" in line]
    assert {n.split(".")[0] for n in names} == {"front", "middle", "hind"} and len(set(names)) == 12

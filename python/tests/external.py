"""What the checks by other simulators share (test_sbml.py, test_neuron.py):
stickleg's command, its tight reference, the judgement by `stickleg
compare` and model variants."""
import json
import os
import subprocess

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MODELS = os.path.join(ROOT, "models")
BINARY = os.path.join(ROOT, "target", "release", "stickleg")
# Onsets within 1e-3 ms, angles within 1e-3 degrees (the export issues' bar).
ONSET_TOL_MS = 1e-3
ANGLE_TOL_DEG = 1e-3
# forward: 2 s of walking (748 onsets); switch_fb: through its command at 7027.1 ms.
CASES = [("forward", 2000.0, 748), ("switch_fb", 8000.0, 2944)]
# The three-joint extension (docs/extensions.md), walking forward from rest.
FTI = os.path.join(MODELS, "extensions", "fti_forward.json")
THREE_LEGS = os.path.join(MODELS, "..", "tests", "fixtures", "bodies", "three_weak_pathways_forward.json")


def build():
    subprocess.run(["cargo", "build", "--quiet", "--release", "--bin", "stickleg"], cwd=ROOT, check=True)
    return BINARY


def stickleg(binary, *args, check=True):
    out = subprocess.run([binary, *args], capture_output=True, text=True, encoding="utf-8")
    if check and out.returncode != 0:
        raise AssertionError(f"stickleg {' '.join(args)}: exit {out.returncode}\n{out.stdout}\n{out.stderr}")
    return out


def reference(binary, tmp_path, scenario, t_end):
    """stickleg's tight reference: monolithic BDF at rtol = atol = 1e-10."""
    out = str(tmp_path / ("ref-" + os.path.basename(scenario)))
    stickleg(binary, "run", scenario, "--out", out, "--t-end-ms", str(t_end), "--solver", "monolithic",
             "--rtol", "1e-10", "--atol", "1e-10", "--no-metrics")
    return out


def judge(binary, ref, other, angles="alpha_deg,beta_deg", sensors="trigger"):
    """Every onset within ONSET_TOL_MS, the joint angles (α and β unless
    told) within ANGLE_TOL_DEG, the same sensor switches (the trigger's
    unless told): `stickleg compare` (exit 1 otherwise)."""
    spikes = stickleg(binary, "compare", f"{ref}/spikes.csv", f"{other}/spikes.csv",
                      "--onset-tol-ms", str(ONSET_TOL_MS), "--json", check=False)
    assert spikes.returncode == 0, spikes.stdout + spikes.stderr
    trace = stickleg(binary, "compare", f"{ref}/trace.csv", f"{other}/trace.csv", "--columns",
                     f"{angles},{sensors}", "--rtol", "0", "--atol", str(ANGLE_TOL_DEG),
                     "--onset-tol-ms", str(ONSET_TOL_MS), "--json", check=False)
    assert trace.returncode == 0, trace.stdout + trace.stderr
    return json.loads(spikes.stdout), json.loads(trace.stdout)


def onset_count(folder):
    with open(os.path.join(folder, "spikes.csv"), encoding="utf-8") as f:
        return sum(1 for line in f if line.startswith("MN_"))


def scenario_with_model(tmp_path, scenario, model):
    """A copy of `scenario` in tmp_path that names `model`."""
    with open(os.path.join(MODELS, f"{scenario}.json"), encoding="utf-8") as f:
        s = json.load(f)
    s["model"] = os.path.abspath(model)
    path = str(tmp_path / f"{scenario}-variant.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(s, f)
    return path


def variant(tmp_path, edit):
    """models/leg.json with `edit` applied, in tmp_path."""
    with open(os.path.join(MODELS, "leg.json"), encoding="utf-8") as f:
        m = json.load(f)
    edit(m)
    path = str(tmp_path / "leg-variant.json")
    with open(path, "w", encoding="utf-8") as f:
        json.dump(m, f)
    return path


def stronger_in2_to_mn_ret(m):
    """The mutation both exports are checked on: IN2 → MN_ret's conductance × 1.5."""
    c = next(c for c in m["connections"] if c["pre"] == "IN2" and c["post"] == "MN_ret")
    c["g"]["value"] *= 1.5

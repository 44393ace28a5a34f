"""The Python package against the Rust crate it is built from."""
import json
import os
import shutil
import subprocess
import sys
import threading
import warnings

import numpy as np
import pytest

import stickleg

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
MODELS = os.path.join(ROOT, "models")
FIXTURES = os.path.join(ROOT, "tests", "fixtures")
FORWARD = os.path.join(MODELS, "forward.json")


@pytest.fixture(scope="module")
def model():
    return stickleg.Model()


def inputs_at(model, y, t=0.0):
    c = model.coupling()
    return {"beta_trigger": 1, "forward": 1, "backward": 0, **c.moduli(t)}


def test_state_names_and_units(model):
    assert len(model.state_names) == 48
    assert model.state_names[:2] == ["C1.V", "C1.h"]
    assert model.state_names[-4:] == ["alpha", "alpha_dot", "beta", "beta_dot"]
    assert model.state_units[0] == "mV" and model.state_units[-2] == "rad"
    assert model.input_names == ["beta_trigger", "forward", "backward", "k_pro", "k_ret", "k_lev", "k_dep"]
    # The same model from its file.
    assert stickleg.Model(os.path.join(MODELS, "leg.json")).state_names == model.state_names


def test_rhs_equals_the_rust_rhs_bit_for_bit(model):
    out = subprocess.run(
        ["cargo", "run", "--quiet", "--release", "--example", "rhs_reference", "--", "400"],
        cwd=ROOT, check=True, capture_output=True, text=True, encoding="utf-8",
    )
    cases = json.loads(out.stdout)
    assert len(cases) == 400
    for case in cases:
        dy = model.rhs(0.0, np.array(case["y"]), case["inputs"])
        want = np.array(case["dy"])
        assert dy.view(np.int64).tolist() == want.view(np.int64).tolist()


def test_jacobian_matches_central_differences(model):
    rng = np.random.default_rng(7)
    y0 = model.initial_state()
    inputs = inputs_at(model, y0)
    units = model.state_units
    for _ in range(20):
        y = y0 + np.where(np.array(units) == "mV", rng.uniform(-20, 20, 48), rng.uniform(-0.05, 0.05, 48))
        J = model.jacobian(0.0, y, inputs)
        assert type(J).__name__ == "csc_array", type(J)
        J = J.toarray()
        num = np.zeros((48, 48))
        for j in range(48):
            h = 1e-4 if units[j] == "mV" else 1e-6
            up, down = y.copy(), y.copy()
            up[j] += h
            down[j] -= h
            num[:, j] = (model.rhs(0.0, up, inputs) - model.rhs(0.0, down, inputs)) / (2 * h)
        scale = np.maximum(1.0, np.abs(num))
        assert np.max(np.abs(J - num) / scale) < 1e-5


def test_coupling_follows_onsets_and_filters_within_an_ap(model):
    c = model.coupling()
    before = c.moduli(10.0)
    assert c.onset("MN_ret", 10.0)
    assert not c.onset("MN_ret", 10.0 + 0.5 * model.ap_duration_ms)  # inside the AP
    after = c.moduli(10.0 + model.ap_duration_ms)
    assert after["k_ret"] != before["k_ret"]
    assert c.next_ap_end(10.0) == pytest.approx(10.0 + model.ap_duration_ms)
    with pytest.raises(ValueError, match="MN_pro, MN_ret"):
        c.onset("C1", 20.0)
    with pytest.raises(ValueError, match="time order"):
        c.onset("MN_pro", 5.0)


def test_coupling_refuses_a_time_before_the_last_onset_and_rolls_back(model):
    import copy
    import pickle

    c = model.coupling()
    before = c.copy()
    assert c.onset("MN_pro", 10.0)
    assert c.last_onset_ms == 10.0
    # The closed form holds from the last onset on: an earlier time is an
    # error naming both times, never a modulus of -1e11.
    for call in (c.moduli, c.next_ap_end):
        with pytest.raises(ValueError, match="5 ms is before the last onset fed, at 10 ms"):
            call(5.0)
    # A copy taken before the onset answers for the earlier time, and is
    # independent of the original.
    assert before.moduli(5.0) == model.coupling().moduli(5.0)
    assert before.last_onset_ms == -np.inf
    later = c.moduli(12.5)
    for twin in (c.copy(), copy.copy(c), copy.deepcopy(c), pickle.loads(pickle.dumps(c))):
        assert twin.moduli(12.5) == later
        assert twin.next_ap_end(10.2) == c.next_ap_end(10.2)
        assert not twin.onset("MN_pro", 10.5)  # the AP filter came along
        assert twin.onset("MN_ret", 30.0)
    assert c.moduli(12.5) == later  # the twins' onsets did not reach c
    with pytest.raises(ValueError, match="not a pickled"):
        stickleg._stickleg._coupling_from_state([1.0, 2.0])


def test_bad_input_raises_value_error(model, tmp_path):
    with open(os.path.join(MODELS, "leg.json"), encoding="utf-8") as f:
        spec = json.load(f)
    spec["connections"][0]["g"]["value"] = -1.0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(spec))
    with pytest.raises(ValueError, match=r"connections\[0\]\.g"):
        stickleg.Model(str(bad))
    y = model.initial_state()
    inputs = inputs_at(model, y)
    with pytest.raises(ValueError, match="missing"):
        model.rhs(0.0, y, {k: v for k, v in inputs.items() if k != "k_dep"})
    with pytest.raises(ValueError, match="unknown key"):
        model.rhs(0.0, y, {**inputs, "sideways": 1})
    with pytest.raises(ValueError, match="48 values"):
        model.rhs(0.0, y[:47], inputs)
    y_nan = y.copy()
    y_nan[5] = np.nan
    with pytest.raises(ValueError, match=r"y\[5\]"):
        model.jacobian(0.0, y_nan, inputs)
    with pytest.raises(ValueError, match="0 or 1"):
        model.rhs(0.0, y, {**inputs, "forward": 0.5})
    with pytest.raises(ValueError, match="dt_ms"):
        stickleg.run(FORWARD, t_end_ms=100, dt_ms=0)
    with pytest.raises(ValueError):
        stickleg.run(str(bad), t_end_ms=100)


def test_a_solver_failure_raises_runtime_error_with_the_flag_and_time():
    # (rtol 1e-30, which CVODE refused mid-run, is now refused up front.)
    with pytest.raises(RuntimeError, match=r"CV_\w+.*t = "):
        stickleg.run(FORWARD, t_end_ms=100, dt_ms=50, solver="monolithic", max_steps=5)
    # The interpreter carries on.
    assert stickleg.run(FORWARD, t_end_ms=50).trace["t_ms"][-1] == 50.0


def test_run_gives_the_trace_spikes_metrics_and_targets():
    r = stickleg.run(FORWARD, t_end_ms=2000)
    header = ["t_ms", "alpha_deg", "beta_deg"] + stickleg.Model().state_names
    assert list(r.trace)[: len(header)] == header
    assert list(r.trace)[-1] == "trigger"
    assert r.trace["t_ms"].size == 4001 and r.trace["t_ms"][-1] == 2000.0
    assert set(r.spikes) == {"MN_pro", "MN_ret", "MN_lev", "MN_dep"}
    assert all(np.all(np.diff(v) > 0) for v in r.spikes.values())
    assert r.info["format"] == "stickleg-run/3"
    assert r.metrics["step_period_ms"]["n"] >= 1
    period = r.target("step_period")
    assert period["verdict"] == "pass" and abs(period["value"] - 500) < 25
    pd = pytest.importorskip("pandas")
    df = r.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.index.name == "t_ms"


def test_the_three_joint_leg_runs_and_saves_as_the_cli_writes_it(binary, tmp_path):
    """models/extensions/leg_fti.json (a third joint in its `joints` table):
    the run's trace names the joint's angle, moduli and forces, its spikes
    the joint's motoneurons, and Result.save writes the bytes `stickleg run`
    writes for the same scenario."""
    fti = os.path.join(ROOT, "models", "extensions", "fti_forward.json")
    r = stickleg.run(fti, t_end_ms=600)
    for column in ["gamma_deg", "gamma", "gamma_dot", "k_flx", "k_ext", "F_flx", "F_ext"]:
        assert column in r.trace, column
    assert list(r.trace)[:4] == ["t_ms", "alpha_deg", "beta_deg", "gamma_deg"]
    assert {"MN_flx", "MN_ext"} <= set(r.spikes) and len(r.spikes["MN_flx"]) > 20
    assert stickleg.Model(os.path.join(ROOT, "models", "extensions", "leg_fti.json")).state_names[-2:] == [
        "gamma", "gamma_dot"]
    r.save(tmp_path / "py")
    cli = tmp_path / "cli"
    subprocess.run([binary, "run", fti, "--t-end-ms", "600", "--out", str(cli)], check=True, capture_output=True)
    for name in ["trace.csv", "spikes.csv"]:
        with open(tmp_path / "py" / name, "rb") as a, open(cli / name, "rb") as b:
            assert a.read() == b.read(), name


def test_the_docstrings_shapes_and_names_hold_for_a_three_joint_leg():
    """What Result, Scenario, Model and Coupling say of their shapes and
    names holds for models/extensions/leg_fti.json, whose joints table has
    three joints: 70 states, three angle columns, six motoneurons and
    moduli."""
    fti = os.path.join(ROOT, "models", "extensions", "fti_forward.json")
    s = stickleg.Scenario(fti)
    names = s.model.state_names
    assert len(names) == 70 and s.y0.shape == (70,)
    r = stickleg.run(fti, t_end_ms=60)
    assert r.y.shape == (70, len(r.t)) and r.names == names
    columns = list(r.trace)
    assert columns[:4] == ["t_ms", "alpha_deg", "beta_deg", "gamma_deg"]
    assert columns[4:4 + 70] == names
    moduli = [c for c in columns if c.startswith("k_")]
    forces = [c for c in columns if c.startswith("F_")]
    assert len(moduli) == len(forces) == 6 and columns[-13:] == moduli + forces + ["trigger"]
    assert len(r.spikes) == 6
    k = s.coupling().moduli(0.0)
    assert sorted(k) == sorted(moduli)
    inputs = {**{n: 0.0 for n in s.model.input_names if not n.startswith("k_")}, **k}
    assert s.model.rhs(0.0, s.y0, inputs).shape == (70,)
    assert s.model.jacobian(0.0, s.y0, inputs).shape == (70, 70)


def test_a_first_format_model_file_is_read_with_a_warning():
    """tests/fixtures/leg_model1.json (models/leg.json in stickleg-model/1):
    read as the current format, the same states, with a UserWarning that
    says how to upgrade it."""
    old = os.path.join(ROOT, "tests", "fixtures", "leg_model1.json")
    with pytest.warns(UserWarning, match=r"stickleg-model/1.*stickleg upgrade"):
        m = stickleg.Model(old)
    assert m.state_names == stickleg.Model().state_names
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        stickleg.Model()


def test_a_run_s_joint_metrics_name_every_joint():
    """Result.joint_metrics: the FTi joint's flexor fires in stance, its
    extensor in swing, as run.json's joint_metrics (recounted from the run's
    files in tests/suite/paper/joint_metrics.rs) say."""
    r = stickleg.run(os.path.join(ROOT, "models", "extensions", "fti_forward.json"), t_end_ms=2600)
    assert list(r.joint_metrics) == ["pr", "ld", "fti"]
    flexor, extensor = r.joint_metrics["fti"]["muscles"]
    assert (flexor["muscle"], extensor["muscle"]) == ("flexor", "extensor")
    assert flexor["share_in_stance"] > 0.9 and extensor["share_in_stance"] < 0.1
    assert r.joint_metrics["fti"]["steps"] >= 2
    assert r.joint_metrics["fti"]["angle_min_deg"]["mean"] < 65.0


def test_the_three_joint_leg_s_model_and_coupling_carry_its_muscles():
    """Model and Coupling of a leg with a third joint: its moduli are inputs
    of the right-hand side, its motoneurons drive them, and a pickled
    Coupling keeps them."""
    import pickle

    m = stickleg.Model(os.path.join(ROOT, "models", "extensions", "leg_fti.json"))
    assert m.input_names[-6:] == ["k_pro", "k_ret", "k_lev", "k_dep", "k_flx", "k_ext"]
    assert {"MN_flx", "MN_ext"} <= set(m.motoneuron_index)
    y = m.initial_state()
    assert y.size == len(m.state_names) == 70 and abs(np.degrees(y[-2]) - 85.0) < 1e-12
    c = m.coupling()
    # γ starts midway, a tie: the flexed posture's moduli (the smaller angle).
    assert (c.moduli(0.0)["k_flx"], c.moduli(0.0)["k_ext"]) == (1000.0, 522.1)
    assert c.onset("MN_ext", 1.0)
    later = c.moduli(3.0)
    # Toward the extended posture's (50, 486.8), far faster than the decay alone.
    assert later["k_flx"] < m.coupling().moduli(3.0)["k_flx"] - 500.0
    assert pickle.loads(pickle.dumps(c)).moduli(3.0) == later
    inputs = {n: 0.0 for n in m.input_names}
    inputs.update(later)
    dy = m.rhs(0.0, y, inputs)
    assert dy.size == 70 and dy[-1] != 0.0
    del inputs["k_flx"]
    with pytest.raises(ValueError, match='missing "k_flx"'):
        m.rhs(0.0, y, inputs)
    with pytest.raises(ValueError, match="MN_flx"):
        c.onset("MN_nope", 5.0)


def test_a_scenario_given_as_a_dict_runs_as_its_file():
    """A dict with a scenario file's keys is checked and run as the file:
    the same numbers; without "model" it runs the built-in model; a bad
    value is a ModelError naming its key."""
    spec = json.load(open(FORWARD, encoding="utf-8"))
    spec["model"] = os.path.join(ROOT, "models", "leg.json")
    a = stickleg.run(spec, t_end_ms=300)
    b = stickleg.run(FORWARD, t_end_ms=300)
    assert np.array_equal(a.y, b.y) and a.spikes.keys() == b.spikes.keys()
    del spec["model"]
    assert np.array_equal(stickleg.run(spec, t_end_ms=300).y, b.y)
    spec["alpha0_deg"] = 1e9
    with pytest.raises(stickleg.ModelError) as e:
        stickleg.run(spec, t_end_ms=300)
    assert e.value.path == "alpha0_deg" and "scenario (dict)" in str(e.value)


def test_rhs_fn_is_the_rhs_with_its_inputs_read_once(model):
    y0 = model.initial_state()
    inputs = inputs_at(model, y0)
    f = model.rhs_fn(inputs)
    for y in (y0, list(y0), y0[::-1][::-1].copy()):
        assert np.array_equal(f(0.0, y), model.rhs(0.0, y0, inputs))
    with pytest.raises(ValueError, match=r"^y: must have 48 values"):
        f(0.0, y0[:3])
    with pytest.raises(ValueError, match=r"^inputs: unknown key"):
        model.rhs_fn({**inputs, "nope": 1.0})


def test_a_model_pickles_as_its_text(tmp_path):
    """A pickled Model is rebuilt from the file's text: it unpickles after
    the file is gone, as the same subclass, with the same right-hand side."""
    import pickle
    import shutil

    src = tmp_path / "leg.json"
    shutil.copy(os.path.join(ROOT, "models", "leg.json"), src)
    m = stickleg.Model(src)
    data = pickle.dumps(m)
    src.unlink()
    twin = pickle.loads(data)
    assert type(twin) is stickleg.Model and twin.state_names == m.state_names
    y0 = m.initial_state()
    inputs = inputs_at(m, y0)
    assert np.array_equal(twin.rhs(0.0, y0, inputs), m.rhs(0.0, y0, inputs))
    assert pickle.loads(pickle.dumps(stickleg.Model())).state_names == m.state_names


def test_compare_reports_like_the_command(tmp_path):
    golden = os.path.join(ROOT, "tests", "golden")
    trace = next(os.path.join(golden, f) for f in sorted(os.listdir(golden)) if f.endswith(".csv") and "spikes" not in f)
    same = stickleg.compare(trace, trace)
    assert same["pass"] and same["columns"]
    other = tmp_path / "other.csv"
    lines = open(trace, encoding="utf-8").read().splitlines()
    header = [l for l in lines if not l.startswith("#")][0].split(",")
    col = header.index("alpha_deg")
    body = []
    for l in lines:
        if l.startswith("#") or l.startswith("t_ms"):
            body.append(l)
        else:
            v = l.split(",")
            v[col] = str(float(v[col]) + 1.0)
            body.append(",".join(v))
    other.write_text("\n".join(body) + "\n")
    shifted = stickleg.compare(trace, str(other), rtol=1e-3, atol=1e-3)
    assert not shifted["pass"]
    assert [c["column"] for c in shifted["columns"] if not c["pass"]] == ["alpha_deg"]
    # A path object works; a tolerance out of range is named as the argument.
    assert stickleg.compare(trace, other)["pass"] is False
    with pytest.raises(ValueError, match=r"^atol: must be finite and > 0"):
        stickleg.compare(trace, other, atol=0.0)
    with pytest.raises(ValueError, match=r"^onset_tol_ms: must be finite and ≥ 0"):
        stickleg.compare(trace, other, onset_tol_ms=-1.0)


def test_compare_takes_two_results_and_judges_them_as_their_files(tmp_path):
    """Two runs in memory are compared by the same rules as the files they
    write: the same per-column and per-neuron numbers; a changed column
    fails alone; a Result with a path is a TypeError."""
    a = stickleg.run(FORWARD, t_end_ms=400, out=tmp_path / "a")
    b = stickleg.run(FORWARD, t_end_ms=400, rtol=1e-5, out=tmp_path / "b")
    held = stickleg.compare(a, b)
    files = stickleg.compare(tmp_path / "a" / "trace.csv", tmp_path / "b" / "trace.csv")
    spikes = stickleg.compare(tmp_path / "a" / "spikes.csv", tmp_path / "b" / "spikes.csv")
    strip = lambda cs: [{k: v for k, v in c.items()} for c in cs]
    assert strip(held["trace"]["columns"]) == strip(files["columns"])
    assert held["spikes"]["neurons"] == spikes["neurons"]
    assert held["pass"] == (files["pass"] and spikes["pass"])
    assert stickleg.compare(a, a)["pass"]
    c = stickleg.run(FORWARD, t_end_ms=400)
    # A Result is read-only: a changed one is made as a new Result.
    c = stickleg.Result(
        list(c.trace),
        [v + 1.0 if k == "alpha_deg" else v for k, v in c.trace.items()],
        dict(c.spikes),
        c._record,
        c.units,
    )
    shifted = stickleg.compare(a, c)
    assert shifted["spikes"]["pass"] and not shifted["pass"]
    assert [c["column"] for c in shifted["trace"]["columns"] if not c["pass"]] == ["alpha_deg"]
    with pytest.raises(TypeError, match="two Results or two paths"):
        stickleg.compare(a, tmp_path / "a" / "trace.csv")


def test_two_threads_run_side_by_side():
    results = []

    def one():
        results.append(stickleg.run(FORWARD, t_end_ms=1000))

    threads = [threading.Thread(target=one) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 2
    assert np.array_equal(results[0].trace["alpha_deg"], results[1].trace["alpha_deg"])


@pytest.mark.parametrize("script", ["scipy_closed_loop.py", "tour.py", "parallel_runs.py"])
def test_examples_run(script, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "STICKLEG_OUT": str(tmp_path)}
    out = subprocess.run([sys.executable, os.path.join(ROOT, "examples", script)], cwd=tmp_path, env=env, capture_output=True, text=True, encoding="utf-8")
    print(out.stdout)
    assert out.returncode == 0, out.stdout + out.stderr
    check_quoted_figures(script, out.stdout)


def check_quoted_figures(script, stdout):
    """docs/python.md quotes what the examples print: checked here, where they run."""
    import re

    with open(os.path.join(ROOT, "docs", "python.md"), encoding="utf-8") as f:
        doc = " ".join(f.read().split())

    def short(x):  # 4.8e-05 as the page writes it: 4.8e-5
        mantissa, exponent = f"{x:.1e}".split("e")
        return f"{mantissa}e{int(exponent)}"

    if script == "scipy_closed_loop.py":
        rows = re.findall(r"^\S+: (\d+) onsets \(stickleg (\d+)\), largest difference (\S+) ms$", stdout, re.M)
        assert rows and all(a == b for a, b, _ in rows), stdout
        total, worst = sum(int(a) for a, _, _ in rows), max(float(w) for _, _, w in rows)
        quoted = f"the same {total} onsets, the largest difference {short(worst)} ms"
        with open(os.path.join(ROOT, "README.md"), encoding="utf-8") as f:
            readme = " ".join(f.read().split())
        assert "agrees with stickleg within 5e-5 ms" in readme and worst < 5e-5, worst
    elif script == "tour.py":
        shifts = [float(x) for x in re.findall(r"largest shift (\S+) ms$", stdout, re.M)]
        p1, p2 = (float(x) for x in re.search(r"step period (\S+) ms at rtol 1e-7, (\S+) ms at rtol 1e-5", stdout).groups())
        quoted = f"(onsets up to {max(shifts):.2g} ms, the step period by {abs(p1 - p2):.3f} ms)"
    else:
        return
    assert quoted in doc, f"docs/python.md should say {quoted!r}"


def test_python_refuses_what_the_command_refuses(model, tmp_path):
    # The runaway guards of `stickleg run`.
    with pytest.raises(ValueError, match="t_end_ms: 1e308 ms is longer"):
        stickleg.run(FORWARD, t_end_ms=1e308)
    with pytest.raises(ValueError, match="dt_ms: .*1e-12 ms"):
        stickleg.run(FORWARD, t_end_ms=14000, dt_ms=1e-12)
    # A scenario is checked by the command's own code.
    with open(FORWARD, encoding="utf-8") as f:
        spec = json.load(f)
    spec["model"] = os.path.join(MODELS, "leg.json")
    for key, value, message in [
        ("t_end_ms", -1, r"`t_end_ms`: must be finite and > 0"),
        ("alpha0_deg", 1000, r"`alpha0_deg`: must lie in the model's alpha range"),
    ]:
        bad = dict(spec, **{key: value})
        bad.pop("start")
        p = tmp_path / f"bad_{key}.json"
        p.write_text(json.dumps(bad))
        with pytest.raises(ValueError, match=message):
            stickleg.Scenario(str(p))
    with pytest.raises(ValueError, match="is a model file"):
        stickleg.Scenario(os.path.join(MODELS, "leg.json"))
    with pytest.raises(ValueError, match="alpha0_deg: must lie"):
        model.initial_state(1000.0, 30.0)
    with pytest.raises(ValueError, match="beta0_deg: must lie"):
        model.coupling(beta0_deg=float("nan"))
    k0 = model.coupling().moduli(0.0)
    with pytest.raises(ValueError, match='k0: unknown key "k_foo"'):
        model.coupling({**k0, "k_foo": 1.0})


def test_ctrl_c_stops_a_run():
    import signal

    code = (
        "import signal, sys, stickleg\n"
        # A child started from a background job inherits SIGINT ignored
        # (and Python then installs no handler): take Python's own.
        "signal.signal(signal.SIGINT, signal.default_int_handler)\n"
        "print('started', flush=True)\n"
        "try:\n"
        f"    stickleg.run({FORWARD!r}, t_end_ms=1e6)\n"
        "except KeyboardInterrupt:\n"
        "    print('interrupted', flush=True)\n"
        "    sys.exit(3)\n"
    )
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True, encoding="utf-8")
    assert p.stdout.readline().strip() == "started"
    import time

    time.sleep(1.0)  # into the integration
    p.send_signal(signal.SIGINT)
    out, _ = p.communicate(timeout=300)  # a hang guard, not a verdict
    assert p.returncode == 3 and "interrupted" in out


def test_the_api_table_of_docs_python_md_gives_the_real_signatures():
    import ast
    import inspect
    import re

    with open(os.path.join(ROOT, "docs", "python.md"), encoding="utf-8") as f:
        doc = f.read()
    checked = 0
    for name in ["run", "compare", "view"]:
        m = re.search(rf"`stickleg\.{name}\(([^`]*)\)`", doc)
        assert m, f"docs/python.md has no row for stickleg.{name}"
        shown = []
        for p in (p.strip() for p in m.group(1).split(",") if p.strip() not in ("", "*")):
            key, _, value = p.partition("=")
            shown.append((key, ast.literal_eval(value) if value else inspect.Parameter.empty))
        real = [
            (p.name, p.default)
            for p in inspect.signature(getattr(stickleg, name)).parameters.values()
        ]
        assert shown == real, f"stickleg.{name}: docs {shown}, code {real}"
        checked += 1
    assert checked == 3


def test_the_examples_lengths_in_docs_python_md_are_the_examples():
    import re

    with open(os.path.join(ROOT, "docs", "python.md"), encoding="utf-8") as f:
        doc = f.read()
    with open(os.path.join(ROOT, "examples", "parallel_runs.py"), encoding="utf-8") as f:
        t_end = float(re.search(r"^T_END = ([0-9.]+)", f.read(), re.M).group(1))
    assert f"each run {t_end:.0f} ms" in doc


def run_without_files(tmp_path, code, *args):
    """Runs `code` in a fresh interpreter from an empty folder with TMPDIR a
    plain file (so no folder can be made under it, even by root); asserts
    it succeeded and left the folder empty; returns its stdout as JSON."""
    blocker = tmp_path / "not-a-folder"
    blocker.write_text("")
    cwd = tmp_path / "cwd"
    cwd.mkdir()
    env = {**os.environ, "TMPDIR": str(blocker), "TMP": str(blocker), "TEMP": str(blocker)}
    out = subprocess.run([sys.executable, "-c", code, *args], cwd=cwd, env=env,
                         capture_output=True, text=True, encoding="utf-8")
    assert out.returncode == 0, out.stderr
    assert os.listdir(cwd) == []
    return json.loads(out.stdout)


def test_run_writes_no_file_and_gives_the_commands_numbers(tmp_path):
    """stickleg.run holds the run in memory: with TMPDIR a plain file (so
    no folder can be made under it, even by root) and an empty working
    folder it runs, leaves the folder empty, and gives the same f64 values
    as the trace.csv and spikes.csv `stickleg run` writes."""
    code = (
        "import json, sys, stickleg\n"
        "r = stickleg.run(sys.argv[1], t_end_ms=1000)\n"
        "json.dump({'trace': {k: v.tolist() for k, v in r.trace.items()},"
        " 'spikes': {k: v.tolist() for k, v in r.spikes.items()}}, sys.stdout)\n"
    )
    got = run_without_files(tmp_path, code, FORWARD)

    subprocess.run(["cargo", "build", "--quiet", "--release", "--bin", "stickleg"], cwd=ROOT, check=True)
    folder = tmp_path / "cli"
    subprocess.run([os.path.join(ROOT, "target", "release", "stickleg"), "run", FORWARD,
                    "--t-end-ms", "1000", "--out", str(folder)], check=True, capture_output=True)
    rows = [l.split(",") for l in (folder / "trace.csv").read_text(encoding="utf-8").splitlines()
            if not l.startswith("#")]
    header, body = rows[0], rows[1:]
    assert list(got["trace"]) == header
    for i, name in enumerate(header):
        assert got["trace"][name] == [float(r[i]) for r in body], name
    onsets = {}
    for l in (folder / "spikes.csv").read_text(encoding="utf-8").splitlines()[2:]:
        neuron, t = l.split(",")
        onsets.setdefault(neuron, []).append(float(t))
    assert {k: v for k, v in got["spikes"].items() if v} == onsets


def test_run_with_out_writes_the_commands_folder_and_view_draws_it(tmp_path):
    """out=DIR writes the folder `stickleg run --out` writes: the same bytes
    of trace.csv and spikes.csv, a run.json `stickleg verify` accepts; the
    arrays returned are those of the files; view() draws the folder."""
    subprocess.run(["cargo", "build", "--quiet", "--release", "--bin", "stickleg"], cwd=ROOT, check=True)
    exe = os.path.join(ROOT, "target", "release", "stickleg")
    cli = tmp_path / "cli"
    subprocess.run([exe, "run", FORWARD, "--t-end-ms", "600", "--out", str(cli)], check=True, capture_output=True)
    py = tmp_path / "py"
    r = stickleg.run(FORWARD, t_end_ms=600, out=py)
    for name in ("trace.csv", "spikes.csv"):
        assert (py / name).read_bytes() == (cli / name).read_bytes(), name
    subprocess.run([exe, "verify", str(py)], check=True, capture_output=True)
    rows = [l.split(",") for l in (py / "trace.csv").read_text(encoding="utf-8").splitlines() if not l.startswith("#")]
    assert r.trace["alpha_deg"].tolist() == [float(x[rows[0].index("alpha_deg")]) for x in rows[1:]]
    page = stickleg.view(py)
    assert page == str(py / "view.html") and os.path.getsize(page) > 10_000
    # Result.save writes the same folder after the fact: the same bytes of
    # all three files (run.json included: the same record, the same sha256).
    saved = tmp_path / "saved"
    assert r.save(saved) == str(saved)
    for name in ("trace.csv", "spikes.csv", "run.json"):
        assert (saved / name).read_bytes() == (py / name).read_bytes(), name
    subprocess.run([exe, "verify", str(saved)], check=True, capture_output=True)
    # A switch run (trigger changes, all four motoneurons spiking) too.
    sw = stickleg.run(os.path.join(ROOT, "models", "switch_fb.json"), t_end_ms=7600, out=tmp_path / "sw")
    assert all(len(v) > 0 for v in sw.spikes.values()) and sw.info["trigger_switch_count"] > 0
    sw.save(tmp_path / "sw2")
    for name in ("trace.csv", "spikes.csv", "run.json"):
        assert (tmp_path / "sw2" / name).read_bytes() == (tmp_path / "sw" / name).read_bytes(), name
    # A folder that cannot be one is refused, naming the argument, before any work.
    with pytest.raises(ValueError, match=r"^out: "):
        stickleg.run(FORWARD, t_end_ms=600, out=py / "trace.csv")
    with pytest.raises(ValueError, match=r"^step_ms: must be finite and > 0"):
        stickleg.view(py, step_ms=0)
    with pytest.raises(ValueError, match=r"^from_ms: must be before to_ms, got 500 and 100$"):
        stickleg.view(py, from_ms=500, to_ms=100)
    with pytest.raises(ValueError, match=r"^to_ms: must be finite, got inf$"):
        stickleg.view(py, to_ms=float("inf"))


def test_run_takes_the_commands_solver_choices_in_pythons_names():
    mono = stickleg.run(FORWARD, t_end_ms=200, solver="monolithic", method="bdf", linear_solver="klu", rtol=1e-8)
    solver = mono.info["solver"]
    assert solver["integration"].startswith("monolithic")
    (only,) = solver["instances"]
    assert only["options"]["method"] == "bdf" and only["options"]["linear_solver"] == "klu"
    assert only["options"]["nonlinear"] == {"kind": "newton"} and only["options"]["rtol"] == 1e-8
    part = stickleg.run(FORWARD, t_end_ms=200, instance=["joints=bdf+newton+dense"], atol_mv=1e-5, lead_ms=2.0)
    kinds = {i["kind"]: i for i in part.info["solver"]["instances"]}
    assert kinds["joints"]["options"]["method"] == "bdf"
    # The motoneurons stay on ERKStep, the default, at 30 times the common tolerances.
    assert kinds["motoneurons"]["erk"]["atol"]["mV"] == pytest.approx(3e-4, rel=1e-12)
    assert kinds["network"]["options"]["atol"]["mV"] == pytest.approx(1e-7, rel=1e-12)
    assert part.info["solver"]["lead_ms"] == 2.0
    # The same onsets either way, to the tolerances' accuracy.
    assert np.allclose(mono.spikes["MN_pro"], part.spikes["MN_pro"], atol=1e-2)
    # The followers' order by the command's spelling; a CVODE spelling puts a kind back on CVODE.
    erk = stickleg.run(FORWARD, t_end_ms=200, instance=["motoneurons=erk8@30", "joints=adams+fixed-point"])
    kinds = {i["kind"]: i for i in erk.info["solver"]["instances"]}
    assert kinds["motoneurons"]["erk"]["order"] == 8 and kinds["joints"]["options"]["method"] == "adams"
    assert "options" not in kinds["motoneurons"] and kinds["network"]["options"]["method"] == "adams"
    assert np.allclose(mono.spikes["MN_pro"], erk.spikes["MN_pro"], atol=1e-2)


@pytest.mark.parametrize("kwargs, message", [
    ({"solver": "mono"}, r"^solver: must be one of \"partitioned\", \"monolithic\", got \"mono\""),
    ({"rtol": 2.0}, r"^rtol: must lie in \[1e-15, 1\), got 2"),
    ({"atol": 1e-6, "atol_mv": 1e-3}, r"^atol: .*cannot be combined with atol_mv$"),
    ({"nonlinear": "fixed-point", "linear_solver": "klu"}, r"^linear_solver: .*drop the argument or use nonlinear=\"newton\""),
    ({"jacobian": "finite-difference", "linear_solver": "klu"}, r"^jacobian: finite-difference needs linear_solver=\"dense\""),
    ({"solver": "monolithic", "instance": ["joints=bdf+newton"]}, r"^instance \"joints=bdf\+newton\": applies to solver=\"partitioned\" only"),
    ({"instance": ["legs=bdf+newton"]}, r"^instance \"legs=bdf\+newton\": KIND must be"),
    ({"instance": ["network=erk5"]}, r"^instance \"network=erk5\": erk is for the motoneurons and the joints"),
    ({"max_steps": 0}, r"^max_steps: must be > 0"),
])
def test_a_bad_solver_choice_is_a_value_error_in_pythons_names(kwargs, message):
    with pytest.raises(ValueError, match=message) as e:
        stickleg.run(FORWARD, t_end_ms=100, **kwargs)
    assert "--" not in str(e.value)


def test_result_has_t_and_y_as_scipy_gives_them_with_names_and_units():
    r = stickleg.run(FORWARD, t_end_ms=600)
    m = stickleg.Model()
    assert r.t.shape == (1201,) and r.t[0] == 0.0 and r.t[-1] == 600.0
    assert r.y.shape == (48, 1201)
    assert r.names == m.state_names and r.units == m.state_units
    # The trace's state columns are y's rows, not copies.
    i = r.names.index("alpha")
    assert np.shares_memory(r.trace["alpha"], r.y)
    assert np.array_equal(np.degrees(r.y[i]), r.trace["alpha_deg"])
    assert r.column_units["t_ms"] == "ms" and r.column_units["MN_pro.V"] == "mV"
    assert r.column_units["k_pro"] == "mN/mm^2" and r.column_units["F_dep"] == "mN"
    assert r.column_units["alpha_deg"] == "deg" and r.column_units["trigger"] == "1"
    assert repr(r).startswith("<stickleg.Result: 1201 rows to 600 ms, ")
    html = r._repr_html_()
    assert "stickleg.Result" in html and "1201 rows" in html


def test_result_to_xarray_carries_the_units():
    xr = pytest.importorskip("xarray")
    r = stickleg.run(FORWARD, t_end_ms=200)
    ds = r.to_xarray()
    assert isinstance(ds, xr.Dataset)
    assert ds["MN_pro.V"].attrs["units"] == "mV" and ds["t_ms"].attrs["units"] == "ms"
    assert np.array_equal(ds["alpha_deg"].values, r.trace["alpha_deg"])


def test_targets_as_a_data_frame():
    pd = pytest.importorskip("pandas")
    r = stickleg.run(FORWARD, t_end_ms=2000)
    df = r.targets_frame()
    assert isinstance(df, pd.DataFrame) and "step_period" in df.index
    assert df.loc["step_period", "verdict"] == "pass"


def test_package_exceptions_say_where_and_when(tmp_path):
    with open(os.path.join(MODELS, "leg.json"), encoding="utf-8") as f:
        bad = json.load(f)
    bad["bogus"] = 1
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(bad), encoding="utf-8")
    with pytest.raises(stickleg.ModelError) as e:
        stickleg.Model(path)
    assert isinstance(e.value, ValueError) and e.value.path == "bogus" and e.value.file == str(path)
    assert type(e.value).__module__ == "stickleg" and type(e.value).__name__ == "ModelError"
    with pytest.raises(stickleg.SolverError) as e:
        stickleg.run(FORWARD, t_end_ms=100, dt_ms=50, solver="monolithic", max_steps=5)
    assert isinstance(e.value, RuntimeError)
    assert e.value.flag == "CV_TOO_MUCH_WORK" and 0.0 <= e.value.t_ms < 100.0
    assert "hint: raise max_steps" in str(e.value) and "--" not in str(e.value)


def test_a_shipped_scenario_runs_from_any_folder_without_files(tmp_path):
    """The notebook case: another folder, no clone at hand, TMPDIR unusable;
    the shipped switch_fb runs with the monolithic BDF setup and gives the
    same numbers as the file in models/."""
    assert stickleg.scenarios() == ["forward", "backward", "switch_fb", "switch_bf"]
    code = (
        "import json, sys, stickleg\n"
        "s = stickleg.scenario('switch_fb')\n"
        "r = stickleg.run(s, t_end_ms=1200, solver='monolithic', method='bdf')\n"
        "json.dump({'repr': repr(s), 'alpha': r.trace['alpha_deg'].tolist(),"
        " 'pro': r.spikes['MN_pro'].tolist(), 'scenario': r.info['scenario']['path']}, sys.stdout)\n"
    )
    got = run_without_files(tmp_path, code)
    assert got["repr"].startswith("<stickleg.Scenario 'switch_fb' (shipped 'switch_fb'): ")
    assert got["scenario"] == "switch_fb.json (shipped with stickleg)"
    with pytest.warns(stickleg.RunWarning, match="Backward at 7027.1 ms"):
        ref = stickleg.run(os.path.join(MODELS, "switch_fb.json"), t_end_ms=1200, solver="monolithic", method="bdf")
    assert got["alpha"] == ref.trace["alpha_deg"].tolist() and got["pro"] == ref.spikes["MN_pro"].tolist()
    with pytest.raises(ValueError, match=r'^name: no scenario "sideways".*forward, backward, switch_fb, switch_bf'):
        stickleg.scenario("sideways")
    # The shipped scenario's start is the file's.
    assert np.array_equal(stickleg.scenario("forward").y0, stickleg.Scenario(FORWARD).y0)


def test_models_dir_holds_the_repositorys_model_files_and_they_run():
    """models_dir() names a folder inside the installed package (not the
    clone) with the same bytes as models/, and its scenario files run as
    files do, their model found beside them."""
    where = stickleg.models_dir()
    assert os.path.isdir(where) and not os.path.samefile(where, MODELS)
    names = sorted(n for n in os.listdir(MODELS) if n.endswith(".json"))
    files = sorted(n for n in os.listdir(where) if n.endswith(".json"))
    assert files == names == ["backward.json", "forward.json", "leg.json", "switch_bf.json", "switch_fb.json"]
    assert os.path.isdir(os.path.join(where, "extensions"))  # test_package checks its files
    for name in names:
        with open(os.path.join(where, name), "rb") as a, open(os.path.join(MODELS, name), "rb") as b:
            assert a.read() == b.read(), name
    from_dir = stickleg.run(os.path.join(where, "forward.json"), t_end_ms=300)
    shipped = stickleg.run(stickleg.scenario("forward"), t_end_ms=300)
    assert np.array_equal(from_dir.y, shipped.y)
    assert np.array_equal(stickleg.Model(os.path.join(where, "leg.json")).initial_state(), stickleg.Model().initial_state())


def test_overrides_change_the_files_numbers_as_an_edited_file_does(tmp_path):
    """overrides={path: value} gives the numbers of a run of the same files
    edited by hand, for a model path and a scenario path; bad overrides are
    refused before any work, naming the override."""
    with open(os.path.join(MODELS, "leg.json"), encoding="utf-8") as f:
        model = json.load(f)
    with open(FORWARD, encoding="utf-8") as f:
        scenario = json.load(f)
    [n] = [n for n in model["neurons"] if n["name"] == "IN2"]
    base = n["parameters"]["g_NaP"]["value"]
    n["parameters"]["g_NaP"]["value"] = base * 1.2
    scenario["beta0_deg"] = scenario["beta0_deg"] + 5.0
    scenario.pop("start", None)  # the settled start is of the unedited files
    (tmp_path / "leg.json").write_text(json.dumps(model), encoding="utf-8")
    (tmp_path / "forward.json").write_text(json.dumps(scenario), encoding="utf-8")
    edited = stickleg.run(tmp_path / "forward.json", t_end_ms=1500)
    unstarted = dict(scenario, model=str(tmp_path / "leg.json"))
    (tmp_path / "plain.json").write_text(json.dumps(dict(unstarted, beta0_deg=scenario["beta0_deg"] - 5.0)), encoding="utf-8")
    changed = {"neurons.IN2.parameters.g_NaP": base * 1.2, "beta0_deg": scenario["beta0_deg"]}
    n["parameters"]["g_NaP"]["value"] = base
    (tmp_path / "leg.json").write_text(json.dumps(model), encoding="utf-8")
    over = stickleg.run(tmp_path / "plain.json", t_end_ms=1500, overrides=changed)
    assert np.array_equal(over.y, edited.y)
    assert all(np.array_equal(over.spikes[k], edited.spikes[k]) for k in edited.spikes)
    assert not np.array_equal(over.y, stickleg.run(tmp_path / "plain.json", t_end_ms=1500).y)
    g = [x for x in over.info["model"]["file"]["neurons"] if x["name"] == "IN2"][0]["parameters"]["g_NaP"]["value"]
    assert g == base * 1.2
    with pytest.raises(ValueError, match=r'^overrides\["drives.nope.g"\]: '):
        stickleg.run(FORWARD, t_end_ms=100, overrides={"drives.nope.g": 1.0})
    with pytest.raises(ValueError, match=r'^overrides\["drives.gapp3.g"\]: must be finite, got NaN'):
        stickleg.run(FORWARD, t_end_ms=100, overrides={"drives.gapp3.g": float("nan")})
    with pytest.raises(TypeError, match=r"^overrides\['drives.gapp3.g'\]: must be a number"):
        stickleg.run(FORWARD, t_end_ms=100, overrides={"drives.gapp3.g": "0.4"})
    with pytest.raises(stickleg.ModelError, match=r"overrides: neurons.IN2.parameters.g_NaP = -1"):
        stickleg.run(FORWARD, t_end_ms=100, overrides={"neurons.IN2.parameters.g_NaP": -1.0})
    # The shipped scenario takes them too.
    shipped = stickleg.run(stickleg.scenario("forward"), t_end_ms=300, overrides={"drives.gapp3.g": 0.3})
    assert shipped.info["model"]["file"]["drives"][2]["g"]["value"] == 0.3


def test_run_warnings_go_through_pythons_warnings():
    with pytest.warns(stickleg.RunWarning, match=r"command Backward at 7027\.1 ms falls at or after the end of this 1000 ms run"):
        r = stickleg.run(stickleg.scenario("switch_fb"), t_end_ms=1000)
    assert r.info["commands_after_t_end_ignored"] == 1


def test_a_run_too_short_to_judge_warns_as_the_command_does():
    with pytest.warns(stickleg.RunWarning, match=r"no complete step cycle after 1000 ms in this 300 ms run"):
        r = stickleg.run(FORWARD, t_end_ms=300)
    assert r.info["targets_judged"] is False and r.targets == []


def test_a_scenario_s_fields_are_read_only_and_say_what_changes_a_run():
    """Setting s.t_end_ms or appending to s.commands used to be ignored in
    silence (the run went its 14000 ms)."""
    s = stickleg.scenario("forward")
    with pytest.raises(AttributeError, match=r"Scenario.t_end_ms is read-only: .*t_end_ms= or overrides="):
        s.t_end_ms = 100
    with pytest.raises(AttributeError):
        s.commands.append({"t_ms": 5.0, "direction": "backward"})
    with pytest.raises(TypeError):
        s.commands[0]["t_ms"] = 5.0
    with pytest.raises(ValueError):
        s.y0[0] = 1.0
    assert s.t_end_ms == 14000.0


def test_a_result_holds_what_ran_and_saves_only_that(tmp_path):
    """A Result changed in place was saved with 10 onsets in spikes.csv and
    160 in run.json, and verify passed it: its arrays are now read-only."""
    r = stickleg.run(FORWARD, t_end_ms=200, rtol=1e-6)
    with pytest.raises(ValueError):
        r.spikes["MN_pro"][0] = 0.0
    with pytest.raises(TypeError):
        r.spikes["MN_pro"] = r.spikes["MN_pro"][:10]
    with pytest.raises(ValueError):
        r.trace["alpha_deg"][:] = 0.0
    with pytest.raises(ValueError):
        r.y[0, 0] = 0.0
    mine = r.spikes["MN_pro"].copy()
    mine[0] = 0.0  # a copy is the user's to change
    r.save(tmp_path / "run")
    spikes = (tmp_path / "run" / "spikes.csv").read_text().splitlines()
    assert sum(1 for line in spikes if line.startswith("MN_pro,")) == r.info["spike_counts"]["MN_pro"]


def test_python_arguments_are_checked_by_type_and_range_before_any_work(tmp_path):
    with pytest.raises(TypeError, match=r"instance: must be a list of KIND=SETUP strings, got the string 'joints=bdf\+newton'"):
        stickleg.run(FORWARD, t_end_ms=20, instance="joints=bdf+newton")
    for bad in (-1, 2.5, True):
        with pytest.raises(ValueError, match=r"anderson: must be a whole number >= 0"):
            stickleg.run(FORWARD, t_end_ms=20, anderson=bad)
    with pytest.raises(ValueError, match=r"anderson: must not exceed the 28 states of the network instance, got 100"):
        stickleg.run(FORWARD, t_end_ms=20, method="adams", nonlinear="fixed-point", anderson=100)
    with pytest.raises(ValueError, match=r"lead_ms: must lie in \[0.1, 1000\] ms, got 1e-4"):
        stickleg.run(FORWARD, t_end_ms=20, lead_ms=1e-4)
    with pytest.raises(ValueError, match=r"instance \"motoneurons=erk5@1e-320\": gives motoneurons.rtol: must lie in"):
        stickleg.run(FORWARD, t_end_ms=20, instance=["motoneurons=erk5@1e-320"])


def test_run_json_records_the_overrides_of_a_run(tmp_path):
    r = stickleg.run(FORWARD, t_end_ms=100, overrides={"drives.gapp3.g": 0.3}, out=tmp_path / "o")
    assert r.info["overrides"] == {"drives.gapp3.g": 0.3}
    with open(tmp_path / "o" / "run.json", encoding="utf-8") as f:
        record = json.load(f)
    assert record["overrides"] == {"drives.gapp3.g": 0.3}
    assert record["model"]["file"]["drives"][2]["g"]["value"] == 0.3
    plain = stickleg.run(FORWARD, t_end_ms=100)
    assert "overrides" not in plain.info
    assert plain.info["model"]["sha256"] != r.info["model"]["sha256"]


def test_no_face_writes_over_a_run_s_own_files(tmp_path):
    stickleg.run(FORWARD, t_end_ms=50, out=tmp_path / "o")
    before = (tmp_path / "o" / "trace.csv").read_bytes()
    with pytest.raises(ValueError, match=r"out: .*trace.csv: is part of the stickleg set"):
        stickleg.view(tmp_path / "o", out=tmp_path / "o" / "trace.csv")
    assert (tmp_path / "o" / "trace.csv").read_bytes() == before
    (tmp_path / "o" / ".git").mkdir()
    (tmp_path / "o" / ".git" / "HEAD").write_text("ref: refs/heads/main\n")
    stickleg.run(FORWARD, t_end_ms=60, out=tmp_path / "o")
    assert (tmp_path / "o" / ".git" / "HEAD").read_text() == "ref: refs/heads/main\n"


def test_a_result_holds_its_rows_at_close_to_their_own_size(tmp_path):
    """A run's columns come to numpy as they are (no list of Python floats
    between): the peak memory of a 100 s run is under 3 times its data (it
    was some 6 times, 5.6 GB for 2e6 rows)."""
    script = tmp_path / "mem.py"
    script.write_text(
        "import resource, sys, warnings\n"
        "import stickleg\n"
        "warnings.simplefilter('ignore')\n"
        "r = stickleg.run(stickleg.scenario('forward'), t_end_ms=float(sys.argv[1]))\n"
        "print(len(r.t) * len(r.trace) * 8, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024)\n"
    )
    def measure(t_end_ms):
        out = subprocess.run([sys.executable, str(script), str(t_end_ms)], capture_output=True, text=True, check=True)
        data, peak = map(int, out.stdout.split())
        return data, peak
    _, base = measure(10)
    data, peak = measure(100_000)
    assert data > 90e6
    assert peak - base < 3 * data, f"{(peak - base) / data:.2f} times the data"


def test_a_body_runs_and_gives_its_results_by_leg(binary, tmp_path):
    """stickleg.run on a body: every column and neuron carries its leg, the
    legs' steps and phases come as body_steps, and leg(name) gives one
    leg's columns and onsets by their plain names; the saved folder is
    the one `stickleg run` writes (verify checks it)."""
    body = os.path.join(FIXTURES, "bodies", "three_weak_pathways_forward.json")
    r = stickleg.run(body, t_end_ms=2500.0)
    assert r.legs == ["front", "middle", "hind"]
    assert r.y.shape[0] == 3 * 48
    assert {"front.alpha_deg", "hind.k_dep", "middle.trigger", "hind_contact_to_middle"} <= set(r.trace)
    assert r.column_units["front.k_pro"] == "mN/mm^2" and r.column_units["hind.F_dep"] == "mN"
    hind = r.leg("hind")
    assert set(hind["spikes"]) == {"MN_pro", "MN_ret", "MN_lev", "MN_dep"}
    assert np.array_equal(hind["trace"]["beta_deg"], r.trace["hind.beta_deg"])
    assert hind["steps"]["steps"] >= 2 and 450 < hind["steps"]["period_ms"] < 550, hind["steps"]
    pairs = [(p["leg"], p["reference"]) for p in r.body_steps["phases"]]
    assert pairs == [("middle", "front"), ("hind", "front"), ("front", "middle"), ("hind", "middle"),
                     ("front", "hind"), ("middle", "hind")]
    with pytest.raises(ValueError, match="'wing' is not a leg of this run"):
        r.leg("wing")
    out = r.save(tmp_path / "run")
    subprocess.run([binary, "verify", out], check=True, capture_output=True)
    cli = tmp_path / "cli"
    subprocess.run([binary, "run", body, "--t-end-ms", "2500", "--out", str(cli)], check=True, capture_output=True)
    for f in ["trace.csv", "spikes.csv"]:
        with open(os.path.join(out, f), "rb") as a, open(cli / f, "rb") as b:
            assert a.read() == b.read(), f


def test_a_body_takes_overrides_by_leg_and_pathway_paths():
    body = os.path.join(FIXTURES, "bodies", "three_weak_pathways_forward.json")
    base = stickleg.run(body, t_end_ms=800.0)
    changed = stickleg.run(body, t_end_ms=800.0, overrides={
        "legs.front.drives.gapp3.g": 0.3, "pathways.hind_contact_to_middle.g": 0.0})
    assert changed.info["model"]["body"]["legs"][0]["overrides"] == {"drives.gapp3.g": 0.3}
    assert changed.info["model"]["body"]["pathways"][1]["g"]["value"] == 0.0
    assert not np.array_equal(base.trace["front.alpha_deg"], changed.trace["front.alpha_deg"])
    with pytest.raises(ValueError, match="names no leg \"wing\""):
        stickleg.run(body, t_end_ms=100.0, overrides={"legs.wing.drives.gapp3.g": 0.3})


def test_the_coordination_figure_script_draws_a_batch(binary, tmp_path):
    """examples/coordination_figure.py (docs/coordination.md) reads the
    columns a body batch writes, here a short two-run version of
    examples/coordination_sweep.json, and writes its figure."""
    with open(os.path.join(ROOT, "examples", "coordination_sweep.json"), encoding="utf-8") as f:
        spec = json.load(f)
    spec["scenario"] = os.path.join(MODELS, "extensions", "three_legs_forward.json")
    spec["t_end_ms"] = 3000
    for v in spec["vary"]:
        v["values"] = [0.55, 0.8]
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec), encoding="utf-8")
    subprocess.run([binary, "batch", str(path), "--out", str(tmp_path / "sweep"), "--quiet"], check=True,
                   capture_output=True)
    figure = tmp_path / "figure.svg"
    env = {**os.environ, "MPLBACKEND": "Agg"}
    out = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "coordination_figure.py"),
                          str(tmp_path / "sweep" / "results.csv"), str(figure)], env=env,
                         capture_output=True, text=True)
    assert out.returncode == 0, out.stdout + out.stderr
    assert figure.read_text(encoding="utf-8").lstrip().startswith("<?xml")

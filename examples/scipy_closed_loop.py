"""The closed loop of models/forward.json integrated by scipy's LSODA, with
stickleg's right-hand side, Jacobian and muscle coupling k(t) only; then
compared with stickleg's own run (CVODE) at the same tolerance.

    python examples/scipy_closed_loop.py [T_END_MS] [TOL]

Spike onsets are upward crossings of the threshold (an onset within one AP
of the previous one of the same motoneuron is not new, the coupling says
so); the beta trigger switches at 38 deg. Each is a terminal solve_ivp
event, as are the AP ends (where k(t) changes its law): the integration
restarts there, as CVODE does. Exits 1 when the spike counts differ or an
onset is more than 0.005 ms off.
"""
import os
import sys
import time

import numpy as np
from scipy.integrate import solve_ivp

import stickleg

ONSET_TOL_MS = 0.005
HERE = os.path.dirname(os.path.abspath(__file__))
FORWARD = os.path.join(HERE, "..", "models", "forward.json")


def lsoda_onsets(path, t_end, tol):
    """The spike onsets [ms] per motoneuron of the scenario at `path`, its
    closed loop integrated by LSODA at rtol = atol = `tol` up to `t_end`."""
    sc = stickleg.Scenario(path)
    m, c = sc.model, sc.coupling()
    names = list(m.motoneuron_index)
    v_index = [m.motoneuron_index[n] for n in names]
    beta, trig = m.alpha_index + 2, np.radians(m.beta_trigger_deg)
    thr = m.spike_threshold_mv
    commands = sorted((float(x["t_ms"]), x["direction"]) for x in sc.commands)
    levels = {"beta_trigger": float(sc.y0[beta] < trig)}

    def direction(d):
        levels["forward"], levels["backward"] = float(d == "forward"), float(d == "backward")

    direction(commands[0][1])
    inputs = lambda t: {**levels, **c.moduli(t)}
    rhs = lambda t, y: m.rhs(t, y, inputs(t))
    jac = lambda t, y: m.jacobian(t, y, inputs(t)).toarray()

    def crossing(i, level, sense):
        ev = lambda t, y: y[i] - level
        ev.terminal, ev.direction = True, sense
        return ev

    t, y = 0.0, sc.y0.copy()
    above = [y[i] >= thr for i in v_index]  # a motoneuron above threshold waits to fall
    onsets = {n: [] for n in names}
    while t < t_end:
        stops = [t_end, c.next_ap_end(t) or np.inf] + [tc for tc, _ in commands if tc > t]
        stop = min(stops)
        events = [crossing(i, thr, -1 if up else 1) for i, up in zip(v_index, above)]
        events.append(crossing(beta, trig, 1 if levels["beta_trigger"] else -1))
        sol = solve_ivp(rhs, (t, stop), y, method="LSODA", jac=jac, rtol=tol, atol=tol, events=events)
        if sol.status < 0:
            raise RuntimeError(f"LSODA failed at t = {sol.t[-1]} ms: {sol.message}")
        t, y = sol.t[-1], sol.y[:, -1]
        for k, name in enumerate(names):
            if sol.t_events[k].size:
                above[k] = not above[k]
                if above[k] and c.onset(name, t):
                    onsets[name].append(t)
        if sol.t_events[4].size:
            levels["beta_trigger"] = 1.0 - levels["beta_trigger"]
        for tc, d in commands:
            if tc == t:
                direction(d)
    return onsets


def main():
    t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 2000.0
    tol = float(sys.argv[2]) if len(sys.argv) > 2 else 1e-9
    started = time.perf_counter()
    try:
        onsets = lsoda_onsets(FORWARD, t_end, tol)
    except RuntimeError as e:
        sys.exit(str(e))
    scipy_s = time.perf_counter() - started
    started = time.perf_counter()
    ref = stickleg.run(FORWARD, t_end_ms=t_end, rtol=tol, atol=tol)
    cvode_s = time.perf_counter() - started
    print(f"{t_end:g} ms of {os.path.basename(FORWARD)} at rtol = atol = {tol:g}")
    print(f"scipy LSODA {scipy_s:.1f} s, stickleg {cvode_s:.2f} s")
    ok = True
    for name, mine in onsets.items():
        mine, theirs = np.array(mine), ref.spikes.get(name, np.array([]))
        same = mine.size == theirs.size
        worst = np.max(np.abs(mine - theirs)) if same and mine.size else float("nan")
        ok &= same and (mine.size == 0 or worst <= ONSET_TOL_MS)
        print(f"{name}: {mine.size} onsets (stickleg {theirs.size}), largest difference {worst:.2e} ms")
    print("agreement:", "yes" if ok else f"NO (needs equal counts and every onset within {ONSET_TOL_MS} ms)")
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()

"""saltus against scipy's solve_ivp (and diffsol), on the same work.

1. Speed: a subset of the paper's Fig-6 sweep (eta values with continued initial conditions,
   200 + 100 periods each) integrated with solve_ivp RK45 at rtol 1e-9 with a terminal event on
   h = z + 2 gamma z' and a restart in the other phase (what the paper did with ode45), and with
   `saltus sweep` on the same grid and period counts.
2. Accuracy: Poincare points of runs from rest against a 30-digit reference: the closed-form
   solution of each phase evaluated in mpmath, with the events located by mpmath's root finder
   (written here, sharing no code with saltus). Its own accuracy is shown by repeating it at 40
   digits.
3. A work-precision diagram (error against time) for RK45 and DOP853 at several tolerances,
   diffsol's Tsit45 (the independent Rust integrator of crates/saltus-crosscheck), and saltus.
"""

import argparse
import json
import math
import os
import subprocess
import sys
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import mpmath as mp  # noqa: E402
import numpy as np  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

GAMMA = 0.1
OMEGA = 0.9
T = 2 * math.pi / OMEGA


# ---------------------------------------------------------------- scipy, as a user would write it
def scipy_periods(eta, x0, periods, method="RK45", rtol=1e-9, atol=1e-12):
    """Poincare points after each of `periods` periods from (0, x0)."""
    a_amp = eta * OMEGA * OMEGA

    def contact(t, y):
        return [y[1], -1.0 - (y[0] + 2 * GAMMA * y[1]) + a_amp * math.cos(OMEGA * t)]

    def flight(t, y):
        return [y[1], -1.0 + a_amp * math.cos(OMEGA * t)]

    def h(t, y):
        return y[0] + 2 * GAMMA * y[1]

    h.terminal = True
    t, y = 0.0, np.array(x0, dtype=float)
    in_contact = h(0.0, y) <= 0
    points = []
    for n in range(1, periods + 1):
        t_end = n * T
        while True:
            h.direction = 1 if in_contact else -1
            sol = solve_ivp(contact if in_contact else flight, (t, t_end), y, method=method,
                            rtol=rtol, atol=atol, events=h)
            if sol.status == 1 and sol.t_events[0].size and sol.t_events[0][0] > t:
                t, y = float(sol.t_events[0][0]), sol.y_events[0][0]
                in_contact = not in_contact
                continue
            t, y = t_end, sol.y[:, -1]
            break
        points.append((float(y[0]), float(y[1])))
    return points


def scipy_sweep(etas, transient, keep):
    x = (-1.0, 0.0)
    out = []
    for eta in etas:
        pts = scipy_periods(eta, x, transient + keep)
        x = pts[-1]
        out.append(pts[transient:])
    return out


# ---------------------------------------------------- the 30-digit reference, closed form in mpmath
def reference_periods(eta, periods, dps=30, samples=400):
    """Poincare points of the run from rest, each phase in closed form at `dps` digits."""
    with mp.workdps(dps):
        g, w_f, eta_m = mp.mpf(GAMMA), mp.mpf(OMEGA), mp.mpf(eta)
        period = 2 * mp.pi / w_f
        a_amp = eta_m * w_f ** 2
        d = 1 - g ** 2
        w = mp.sqrt(d)
        den = (1 - w_f ** 2) ** 2 + (2 * g * w_f) ** 2
        pa, pb = a_amp * (1 - w_f ** 2) / den, a_amp * 2 * g * w_f / den

        def xp(tau):
            c, s = mp.cos(w_f * tau), mp.sin(w_f * tau)
            return (-1 + pa * c + pb * s, w_f * (-pa * s + pb * c))

        def solution(contact, tau0, x0):
            if contact:
                p0 = xp(tau0)
                y0 = (x0[0] - p0[0], x0[1] - p0[1])

                def state(tau):
                    t = tau - tau0
                    e = mp.exp(-g * t)
                    c, s = mp.cos(w * t), mp.sin(w * t) / w
                    p = xp(tau)
                    return (e * ((c + g * s) * y0[0] + s * y0[1]) + p[0],
                            e * (-s * y0[0] + (c - g * s) * y0[1]) + p[1])
            else:
                u0 = x0[0] + eta_m * mp.cos(w_f * tau0)
                v0 = x0[1] - eta_m * w_f * mp.sin(w_f * tau0)

                def state(tau):
                    t = tau - tau0
                    return (u0 + v0 * t - t * t / 2 - eta_m * mp.cos(w_f * tau),
                            v0 - t + eta_m * w_f * mp.sin(w_f * tau))
            return state

        def h(x):
            return x[0] + 2 * g * x[1]

        tau, x, contact = mp.mpf(0), (mp.mpf(-1), mp.mpf(0)), True
        points = []
        for n in range(1, periods + 1):
            t_end = n * period
            state = solution(contact, tau, x)
            step = period / samples
            a = tau
            while a < t_end:
                b = min(a + step, t_end)
                hb = h(state(b))
                left = hb > 0 if contact else hb < 0
                if left:
                    root = mp.findroot(lambda s: h(state(s)), (a, b), solver="anderson")
                    x = state(root)
                    tau, contact = root, not contact
                    state = solution(contact, tau, x)
                    a = tau
                    continue
                a = b
            x, tau = state(t_end), t_end
            state = solution(contact, tau, x)
            points.append((x[0], x[1]))
        return points


def max_error(points, reference):
    return max(max(abs(mp.mpf(p[0]) - r[0]), abs(mp.mpf(p[1]) - r[1]))
               for run, ref in zip(points, reference) for p, r in zip(run, ref))


# ------------------------------------------------------------------------------------------ saltus
def saltus(root, *args):
    exe = os.environ.get("SALTUS_BIN") or os.path.join(root, "target", "release", "saltus")
    start = time.perf_counter()
    out = subprocess.run([exe, *args], check=True, capture_output=True, text=True).stdout
    return time.perf_counter() - start, json.loads(out)


def best_of(k, f):
    best, result = float("inf"), None
    for _ in range(k):
        start = time.perf_counter()
        result = f()
        best = min(best, time.perf_counter() - start)
    return best, result


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--root", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    quick = args.quick
    n_values, transient, keep = (3, 5, 5) if quick else (16, 200, 100)
    etas = list(np.linspace(0.3, 2.7, n_values))

    # 1. Speed on the sweep subset.
    t_scipy, scipy_points = best_of(1, lambda: scipy_sweep(etas, transient, keep))
    t_saltus = min(saltus(args.root, "sweep", "--param", "eta", "--from", str(etas[0]), "--to",
                          str(etas[-1]), "--steps", str(n_values), "--transient", str(transient),
                          "--keep", str(keep), "--json")[0] for _ in range(5))
    periods_total = n_values * (transient + keep)

    # 2 and 3. Accuracy and work-precision on runs from rest.
    err_etas = [0.2, 1.0, 1.8]
    err_periods = 3 if quick else 20
    reference = [reference_periods(e, err_periods, dps=30) for e in err_etas]
    check = [reference_periods(e, err_periods, dps=40) for e in err_etas]
    ref_accuracy = float(max(abs(a[k] - b[k]) for ra, rb in zip(reference, check)
                             for a, b in zip(ra, rb) for k in range(2)))

    rows = []
    tols = [1e-5, 1e-9] if quick else [1e-3, 1e-5, 1e-7, 1e-9, 1e-11, 1e-13]
    for method in ["RK45", "DOP853"]:
        for tol in tols:
            t, pts = best_of(1, lambda: [scipy_periods(e, (-1.0, 0.0), err_periods, method, tol, tol * 1e-3)
                                          for e in err_etas])
            rows.append({"method": f"scipy {method}", "tol": tol, "seconds": t,
                         "error": float(max_error(pts, reference))})
    wp = os.path.join(args.root, "target", "release", "examples", "workprecision")
    out = subprocess.run([wp, ",".join(map(str, err_etas)), str(err_periods),
                          *[str(t) for t in ([1e-6, 1e-10] if quick else [1e-4, 1e-6, 1e-8, 1e-10, 1e-12, 1e-13])]],
                         check=True, capture_output=True, text=True).stdout
    for line in out.splitlines():
        r = json.loads(line)
        rows.append({"method": "diffsol Tsit45", "tol": r["tol"], "seconds": r["seconds"],
                     "error": float(max_error(r["points"], reference))})

    def saltus_runs():
        pts, secs = [], 0.0
        for e in err_etas:
            s, v = saltus(args.root, "simulate", "--eta", str(e), "--transient", "0", "--periods",
                          str(err_periods), "--samples-per-period", "0", "--json")
            secs += s
            pts.append(v["poincare"])
        return secs, pts
    s_time, s_pts = min((saltus_runs() for _ in range(5)), key=lambda r: r[0])
    s_error = float(max_error(s_pts, reference))
    rows.append({"method": "saltus", "tol": None, "seconds": s_time, "error": s_error})

    rk45_1e9 = next(r for r in rows if r["method"] == "scipy RK45" and r["tol"] == 1e-9)
    summary = {
        "sweep_values": n_values, "transient": transient, "keep": keep,
        "sweep_periods": periods_total,
        "scipy_rk45_rtol_1e-9_seconds": t_scipy, "saltus_seconds": t_saltus,
        "time_ratio": t_scipy / t_saltus,
        "reference_digits": 30, "reference_accuracy_vs_40_digits": ref_accuracy,
        "error_periods": err_periods, "error_etas": err_etas,
        "scipy_rk45_rtol_1e-9_error": rk45_1e9["error"], "saltus_error": s_error,
        "error_ratio": rk45_1e9["error"] / max(s_error, 1e-300),
        "work_precision": rows,
    }
    with open(os.path.join(args.out, "results.json"), "w") as f:
        json.dump(summary, f, indent=1)

    fig, ax = plt.subplots(figsize=(9, 6.5))
    for method, marker in [("scipy RK45", "o-"), ("scipy DOP853", "s-"), ("diffsol Tsit45", "^-")]:
        r = [x for x in rows if x["method"] == method]
        ax.loglog([x["seconds"] for x in r], [max(x["error"], 1e-17) for x in r], marker, label=method)
        for x in r:
            ax.annotate(f"{x['tol']:.0e}", (x["seconds"], max(x["error"], 1e-17)), fontsize=7,
                        textcoords="offset points", xytext=(4, 4))
    ax.loglog([s_time], [max(s_error, 1e-17)], "*", markersize=16, color="black", label="saltus (exact)")
    ax.set_xlabel("time for 3 runs of %d periods (s)" % err_periods)
    ax.set_ylabel("largest error of the Poincare points (vs 30-digit reference)")
    ax.set_title("Work-precision, gamma = 0.1, Omega = 0.9, eta = 0.2, 1.0, 1.8")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(os.path.join(args.out, "work-precision.png"), dpi=120)

    print(f"sweep subset: {n_values} values x {transient}+{keep} periods = {periods_total} periods")
    print(f"  scipy RK45 rtol 1e-9 + events: {t_scipy:.3f} s")
    print(f"  saltus sweep (whole process):  {t_saltus:.4f} s")
    print(f"  time ratio: {t_scipy / t_saltus:.0f}x")
    print(f"reference: 30 digits, agrees with 40 digits to {ref_accuracy:.1e}")
    print(f"error over {err_periods} periods: scipy RK45 1e-9 {rk45_1e9['error']:.2e}, saltus {s_error:.2e}, "
          f"ratio {summary['error_ratio']:.0f}x")
    print("| method | tolerance | time (s) | error |")
    print("|---|---|---|---|")
    for r in rows:
        tol = "exact" if r["tol"] is None else f"{r['tol']:.0e}"
        print(f"| {r['method']} | {tol} | {r['seconds']:.4f} | {r['error']:.2e} |")


if __name__ == "__main__":
    sys.exit(main())

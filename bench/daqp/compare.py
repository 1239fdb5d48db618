#!/usr/bin/env python3
"""Solve QP exchange files with DAQP and with the kernel and compare time and objective.

Each file is a dense QP in the project's exchange format (mpc-spec/src/exchange.rs):
minimize 1/2 x'Px + q'x  s.t.  Gx <= h, Ax = b, lb <= x <= ub, |v| >= 1e20 unbounded.
The kernel runs through `mpc-codegen qp solve FILE --json --repeat R` (a release build; cold
solves of data already loaded: Cholesky, working set, everything but parsing). DAQP runs in
process; its time is the C-measured setup + solve time (factorization included), median
over R repeats (the Python call's wall time is printed too). Prints one table row per file
and a median summary; exits 1 if DAQP disagrees with the kernel on the status or, when both
solved, on the objective beyond --obj-tol (relative).
"""

import argparse
import json
import shutil
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

try:
    import daqp
except ImportError:  # pragma: no cover - reported to the user
    sys.exit("compare.py: DAQP is missing; `pip install daqp numpy`")

INF = 1e20
DAQP_INF = 1e30


def load(path):
    """The file as dense numpy arrays (empty parts become empty arrays)."""
    d = json.loads(Path(path).read_text())
    P = np.array(d.get("P") or [], dtype=float)
    n = P.shape[0]
    q = np.array(d.get("q") or [0.0] * n, dtype=float)

    def mat(key):
        rows = d.get(key) or []
        return np.array(rows, dtype=float).reshape(len(rows), n)

    def vec(key, default):
        v = d.get(key)
        return np.full(n, default) if not v else np.array(v, dtype=float)

    return {
        "name": d.get("name") or Path(path).stem,
        "P": P,
        "q": q,
        "G": mat("G"),
        "h": np.array(d.get("h") or [], dtype=float),
        "A": mat("A"),
        "b": np.array(d.get("b") or [], dtype=float),
        "lb": vec("lb", -np.inf),
        "ub": vec("ub", np.inf),
    }


def clip_inf(v, big):
    v = np.asarray(v, dtype=float).copy()
    v[v >= INF] = big
    v[v <= -INF] = -big
    return v


def objective(qp, x):
    return 0.5 * x @ qp["P"] @ x + qp["q"] @ x


def solve_daqp(qp, repeat):
    """DAQP: bounds first, then G rows (upper only), then equalities (sense 5)."""
    n = qp["P"].shape[0]
    mg, me = qp["G"].shape[0], qp["A"].shape[0]
    A = np.vstack([qp["G"], qp["A"]]) if mg + me else np.zeros((0, n))
    bu = np.concatenate([clip_inf(qp["ub"], DAQP_INF), clip_inf(qp["h"], DAQP_INF), qp["b"]])
    bl = np.concatenate(
        [clip_inf(qp["lb"], DAQP_INF), np.full(mg, -DAQP_INF), qp["b"]]
    )
    sense = np.zeros(n + mg + me, dtype=np.int32)
    sense[n + mg :] = 5
    H = np.ascontiguousarray(qp["P"])
    f = np.ascontiguousarray(qp["q"])
    A = np.ascontiguousarray(A)
    times, walls = [], []
    out = None
    for _ in range(repeat):
        t = time.perf_counter()
        x, fval, flag, info = daqp.solve(H, f, A, bu, bl, sense.copy())
        walls.append(time.perf_counter() - t)
        times.append(info["setup_time"] + info["solve_time"])
        out = (x, fval, flag, info)
    x, fval, flag, info = out
    status = "solved" if flag in (1, 2) else ("infeasible" if flag == -1 else f"exitflag {flag}")
    return {
        "status": status,
        "objective": float(fval) if status == "solved" else float("nan"),
        "iterations": int(info["iterations"]),
        "time_us": 1e6 * statistics.median(times),
        "wall_us": 1e6 * statistics.median(walls),
    }


def solve_kernel(cli, path, repeat):
    out = subprocess.run(
        cli + ["qp", "solve", str(path), "--json", "--repeat", str(repeat)],
        capture_output=True,
        text=True,
        check=False,
    )
    if out.returncode != 0 and not out.stdout.strip():
        raise RuntimeError(f"{path}: mpc-codegen failed: {out.stderr.strip()}")
    r = json.loads(out.stdout)
    return {
        "status": r["status"],
        "objective": float("nan") if r["objective"] is None else float(r["objective"]),
        "iterations": int(r["iterations"]),
        "time_us": float(r["solve_time_us"]),
    }


def agree(a, b, tol):
    if a["status"] != b["status"]:
        return False
    if a["status"] != "solved":
        return True
    return abs(a["objective"] - b["objective"]) <= tol * (1.0 + abs(b["objective"]))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+", help="QP exchange files (or directories of them)")
    ap.add_argument("--repeat", type=int, default=50, help="solves per file (median)")
    ap.add_argument(
        "--cli",
        default=None,
        help="mpc-codegen binary (default: target/release/mpc-codegen, else on PATH)",
    )
    ap.add_argument("--obj-tol", type=float, default=1e-6, help="relative objective tolerance")
    args = ap.parse_args()

    cli = args.cli
    if cli is None:
        here = Path(__file__).resolve().parents[2] / "target" / "release" / "mpc-codegen"
        cli = str(here) if here.exists() else shutil.which("mpc-codegen")
    if cli is None:
        sys.exit("compare.py: no mpc-codegen (cargo build --release -p mpc-codegen; or --cli)")
    files = []
    for f in args.files:
        p = Path(f)
        files += sorted(p.glob("*.json")) if p.is_dir() else [p]

    head = f"{'file':<28} {'n':>4} {'m':>4} {'kernel us':>10} {'it':>4} {'daqp us':>9} {'it':>4}"
    head += f" {'daqp/kern':>9} {'daqp wall':>9} {'|dobj| rel':>10}"
    print(head)
    bad = 0
    ratios, kern_t, daqp_t = [], [], []
    for path in files:
        qp = load(path)
        n = qp["P"].shape[0]
        m = qp["G"].shape[0] + qp["A"].shape[0]
        k = solve_kernel([cli], path, args.repeat)
        d = solve_daqp(qp, args.repeat)
        ok = agree(d, k, args.obj_tol)
        row = f"{qp['name'][:28]:<28} {n:>4} {m:>4} {k['time_us']:>10.1f} {k['iterations']:>4}"
        row += f" {d['time_us']:>9.1f} {d['iterations']:>4} {d['time_us'] / k['time_us']:>9.2f}"
        row += f" {d['wall_us']:>9.1f}"
        if k["status"] == "solved" and d["status"] == "solved":
            rel = abs(d["objective"] - k["objective"]) / (1.0 + abs(k["objective"]))
            row += f" {rel:>10.1e}"
        else:
            row += f" {k['status'] + '/' + d['status']:>10}"
        if not ok:
            row += "  DISAGREE"
            bad += 1
        print(row, flush=True)
        ratios.append(d["time_us"] / k["time_us"])
        kern_t.append(k["time_us"])
        daqp_t.append(d["time_us"])
    summary = (
        f"median over {len(files)} files: kernel {statistics.median(kern_t):.1f} us, "
        f"DAQP {statistics.median(daqp_t):.1f} us, DAQP/kernel {statistics.median(ratios):.2f}"
    )
    print(summary)
    if bad:
        print(f"{bad} file(s) disagree", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()

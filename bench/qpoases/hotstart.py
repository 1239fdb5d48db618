#!/usr/bin/env python3
"""Hot-started qpOASES against the generated solver's warm tick, on the same control ticks.

Each directory holds the QPs of tick sequences written by
`mpc-codegen export SPEC --count K --ticks T --seed S --out DIR` (files NAME_tNN.json, one
sequence per NAME): tick 00 is a random instance, ticks 01..T follow it 1 ms apart. For each
sequence, qpOASES (the paper's solver, through CasADi's `qpoases` plugin, dense) solves tick
00 cold and ticks 01..T hot-started from the tick before, as an MPC loop calls it; its time
is CasADi's `t_proc_solver` (the qpOASES call alone, CPU time), the median of --repeat runs
of the whole sequence. DAQP (cold, C-measured setup + solve) and the kernel (cold,
`mpc-codegen qp solve --repeat`) solve every file too, as in `bench/daqp/compare.py`. With
--tick-loop, the generated solver's warm tick (condensing + solve, on the seed 2024
sequences of the tick bench) is run in the same session for the last columns; export with
`--count 4 --ticks 8 --seed 2024` so that the QPs are those ticks'.

Every solved objective is checked against the file's reference solution (relative
--obj-tol); the exit code is 1 if any solver disagrees.
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "daqp"))
from compare import clip_inf, load, objective, solve_daqp, solve_kernel  # noqa: E402

# CasADi's qpOASES calls OpenBLAS; one thread, as the kernel and DAQP run.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

try:
    import casadi as ca
except ImportError:  # pragma: no cover - reported to the user
    sys.exit("hotstart.py: CasADi is missing; `pip install casadi daqp numpy`")

# qpOASES's own "MPC" option set (Options::setToMPC), spelled as CasADi's plugin options.
EPS = float(np.finfo(float).eps)
QPOASES_MPC = {
    "enableRamping": False,
    "enableFarBounds": True,
    "enableFlippingBounds": False,
    "enableRegularisation": True,
    "enableFullLITests": False,
    "enableNZCTests": False,
    "enableDriftCorrection": 0,
    "enableCholeskyRefactorisation": 0,
    "enableEqualities": True,
    "terminationTolerance": 1e9 * EPS,
    "boundTolerance": 1e6 * EPS,
    "epsNum": -1e3 * EPS,
    "epsDen": 1e3 * EPS,
    "numRefinementSteps": 0,
    "numRegularisationSteps": 1,
}


def dense(M):
    """A CasADi matrix with every entry structural, so that every tick has one sparsity."""
    M = np.atleast_2d(np.asarray(M, dtype=float))
    return ca.DM(ca.Sparsity.dense(*M.shape), M.ravel(order="F"))


def qpoases_sequence(qps, options):
    """One run of a sequence: tick 00 cold, then each tick hot-started from the one before."""
    solver = None
    out = []
    for qp in qps:
        n = qp["P"].shape[0]
        A = np.vstack([qp["G"], qp["A"]]) if qp["G"].size + qp["A"].size else np.zeros((0, n))
        lba = np.concatenate([np.full(qp["G"].shape[0], -np.inf), qp["b"]])
        uba = np.concatenate([clip_inf(qp["h"], np.inf), qp["b"]])
        H, Am = dense(qp["P"]), dense(A)
        if solver is None:
            opts = {"printLevel": "none", "sparse": False, "error_on_fail": False}
            opts.update({"nWSR": 100000}, **options)
            solver = ca.conic("qp", "qpoases", {"h": H.sparsity(), "a": Am.sparsity()}, opts)
        r = solver(
            h=H,
            g=qp["q"],
            a=Am,
            lba=lba,
            uba=uba,
            lbx=clip_inf(qp["lb"], np.inf),
            ubx=clip_inf(qp["ub"], np.inf),
        )
        st = solver.stats()
        x = np.array(r["x"]).ravel()
        out.append(
            {
                "solved": bool(st["success"]),
                "objective": objective(qp, x),
                "iterations": int(st["iter_count"]),
                "time_us": 1e6 * st["t_proc_solver"],
            }
        )
    return out


def tick_loop(binary, spec, rounds):
    """The generated solver's warm tick in us: (median round, fastest round)."""
    out = subprocess.run(
        [binary, spec, "warm", str(rounds)], capture_output=True, text=True, check=True
    ).stdout
    m = re.search(r"rounds min ([0-9.]+) median ([0-9.]+) us", out)
    if not m:
        raise RuntimeError(f"tick_loop {spec}: unexpected output {out!r}")
    return float(m.group(2)), float(m.group(1))


def close(a, b, tol):
    return abs(a - b) <= tol * (1.0 + abs(b))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dirs", nargs="+", help="directories of exported tick sequences")
    ap.add_argument("--cli", required=True, help="mpc-codegen binary (release)")
    ap.add_argument("--tick-loop", help="the tick_loop example binary (release)")
    ap.add_argument("--rounds", type=int, default=200, help="tick_loop rounds")
    ap.add_argument("--repeat", type=int, default=5, help="runs per sequence / file (median)")
    ap.add_argument("--options", choices=["mpc", "default"], default="mpc",
                    help="qpOASES option set (setToMPC, or its defaults)")
    ap.add_argument("--obj-tol", type=float, default=1e-6, help="relative objective tolerance")
    args = ap.parse_args()
    options = QPOASES_MPC if args.options == "mpc" else {}

    head = (
        f"{'spec':<14} {'n':>9} {'m':>9} {'kernel':>8} {'daqp':>8} {'qpO cold':>9} "
        f"{'qpO hot':>9} {'hot min-max':>15} {'it hot':>6} {'tick':>7} {'qpO hot/tick':>12}"
    )
    print(f"times in us (medians); qpOASES options: {args.options}")
    print(head)
    bad = 0
    for d in args.dirs:
        seqs = defaultdict(list)
        for f in sorted(Path(d).glob("*_t*.json")):
            seqs[re.sub(r"_t[0-9]+$", "", f.stem)].append(f)
        if not seqs:
            sys.exit(f"hotstart.py: no NAME_tNN.json files in {d} (export with --ticks)")
        cold, hot, hot_it, kern, daq, dims, spec = [], [], [], [], [], set(), None
        for name, files in sorted(seqs.items()):
            qps = [load(f) for f in files]
            refs = []
            for f in files:
                raw = json.loads(f.read_text())
                spec = (raw.get("meta") or {}).get("spec", name)
                sol = raw.get("solution") or {}
                refs.append(sol.get("objective") if sol.get("status") == "solved" else None)
            runs = [qpoases_sequence(qps, options) for _ in range(args.repeat)]
            for t, qp in enumerate(qps):
                dims.add((qp["P"].shape[0], qp["G"].shape[0] + qp["A"].shape[0]))
                r = runs[-1][t]
                if refs[t] is not None and not (r["solved"] and close(r["objective"], refs[t], args.obj_tol)):
                    print(f"{files[t].name}: qpOASES objective {r['objective']} != {refs[t]}  DISAGREE")
                    bad += 1
                med = statistics.median(run[t]["time_us"] for run in runs)
                (cold if t == 0 else hot).append(med)
                if t > 0:
                    hot_it.append(r["iterations"])
                k = solve_kernel([args.cli], files[t], args.repeat)
                q = solve_daqp(qp, args.repeat)
                for who, s in (("kernel", k), ("DAQP", q)):
                    if refs[t] is not None and not (
                        s["status"] == "solved" and close(s["objective"], refs[t], args.obj_tol)
                    ):
                        print(f"{files[t].name}: {who} objective {s['objective']} != {refs[t]}  DISAGREE")
                        bad += 1
                kern.append(k["time_us"])
                daq.append(q["time_us"])
        ns, ms = [a for a, _ in dims], [b for _, b in dims]
        n, m = f"{min(ns)}-{max(ns)}", f"{min(ms)}-{max(ms)}"
        row = (
            f"{spec:<14} {n:>9} {m:>9} {statistics.median(kern):>8.1f} {statistics.median(daq):>8.1f} "
            f"{statistics.median(cold):>9.0f} {statistics.median(hot):>9.0f} "
            f"{f'{min(hot):.0f}-{max(hot):.0f}':>15} {statistics.mean(hot_it):>6.1f}"
        )
        if args.tick_loop:
            tick, fastest = tick_loop(args.tick_loop, spec, args.rounds)
            row += f" {tick:>7.1f} {statistics.median(hot) / tick:>12.0f}"
        print(row, flush=True)
    print(
        "kernel / daqp: cold solves of each exported file; qpO cold: tick 00 of each sequence; "
        "qpO hot: ticks 01.. hot-started; tick: generated warm tick (condensing + solve), "
        "median round of tick_loop"
    )
    if bad:
        print(f"{bad} solve(s) disagree with the reference", file=sys.stderr)
        sys.exit(1)


if __name__ == "__main__":
    main()

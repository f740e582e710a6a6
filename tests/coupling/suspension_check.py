#!/usr/bin/python3
"""Issue 15's CI check of a small suspension: cases/rbc_suspension_small.toml (8 red cells at 30 % in
unbounded shear, crossing the Lees-Edwards faces, near contact on, haemoglobin inside) run as shipped
through the orchestrator, then short runs of it for the thread and replay checks.
Usage: suspension_check.py SOURCE_DIR BINARY_DIR.

Bounds and where they come from:
  status ok            an overlap (near contact failing) or a blow-up stops the run (exit 3).
  volumes              every cell's volume within 0.5 % of its start at every diagnostics row (the
                       issue's bound; measured 0.33 %).
  mass                 the fluid's books exact to 1e-12 after the faces' mass correction, and the
                       correction itself below 1e-4 of the mass (measured 4.2e-5: the faces'
                       interpolation next to the cells straddling them).
  mu_r                 finite and above 1 (cells at 30 % thicken the plasma). The issue asks for a band
                       from a longer run; the case is not stable beyond about 2000 steps yet
                       (docs/validation/suspension_small.md), so no such band can be stated.
  threads              1 and 2 threads in both solvers give the same particles.csv, byte for byte
                       (200 steps: the cells are in near contact and across the faces from the start).
  replay               each solver alone against the recording of a 200-step coupled run reproduces
                       every message bit for bit.
"""
import csv
import math
import os
import re
import subprocess
import sys
import tempfile

from case_runs import run_case

src, build = sys.argv[1], sys.argv[2]
case = os.path.join(src, "cases", "rbc_suspension_small.toml")
failures = []

def check(name, ok, text):
    print(("ok   " if ok else "FAIL ") + name + ": " + text)
    if not ok:
        failures.append(name + ": " + text)


def run(out, *extra):
    return run_case(os.path.join(build, "bin", "lbfea"), case, out, extra, failures,
                    "run " + " ".join(extra), timeout=900)


def worst_volume_change(folder):
    first, worst = {}, 0.0
    with open(os.path.join(folder, "solid", "particles.csv")) as f:
        for row in csv.DictReader(f):
            p, v = row["particle"], float(row["volume"])
            first.setdefault(p, v)
            worst = max(worst, abs(v / first[p] - 1.0))
    return worst


with tempfile.TemporaryDirectory() as tmp:
    main = os.path.join(tmp, "main")
    s = run(main)
    check("suspension.status", s is not None, "status ok (no overlap, no blow-up)")
    if s:
        m = s["metrics"]
        dv = worst_volume_change(main)
        check("suspension.volumes", dv < 0.005, f"largest |V/V0 - 1| over cells and rows {dv:.2e} (< 0.5 %)")
        books, corr = m["fluid"]["mass_bookkeeping_error"], m["fluid"]["mass_corrected_at_lees_edwards_faces"]
        check("suspension.mass", abs(books) < 1e-12 and abs(corr) < 1e-4,
              f"books off by {books:.1e} (< 1e-12), the faces' correction {corr:.2e} of the mass (< 1e-4)")
        gap = m["solid"]["near_contact"]["min_link_gap"]
        check("suspension.near_contact", gap > 0.0, f"smallest link-wise gap {gap:.4f} (> 0: no overlap)")
        bs = m["solid"]["bulk_stress"]
        mu = bs["mu_r"]
        check("suspension.mu_r", math.isfinite(mu) and mu > 1.0,
              f"mu_r = {mu:.4f} +- {bs['mu_r_standard_error']:.4f} over steps {bs['from_step']}.. "
              "(finite, > 1)")
        print(f"     crossings of the faces: {m['solid']['lees_edwards_crossings']}")

    # 1 and 2 threads in both solvers: the same particles, byte for byte.
    text = {}
    for n in (1, 2):
        out = os.path.join(tmp, f"threads{n}")
        if run(out, "--steps", "200", "--set", f"fluid.threads={n}", "--set", f"solid.threads={n}"):
            with open(os.path.join(out, "solid", "particles.csv")) as f:
                text[n] = f.read()
    check("suspension.threads", len(text) == 2 and text[1] == text[2],
          "particles.csv identical on 1 and 2 threads (200 steps)")

    # Standalone replay of each solver against the recording.
    rec = os.path.join(tmp, "rec")
    if run(rec, "--record", "--steps", "200"):
        for side in ("solid", "fluid"):
            out = os.path.join(tmp, "replay_" + side)
            exe = os.path.join(build, "bin", "lbfea-" + side)
            p = subprocess.run([exe, case, "--steps", "200", "--quiet", "--replay",
                                os.path.join(rec, "coupling.h5"), "--out", out],
                               capture_output=True, text=True, timeout=600)
            log_file = os.path.join(out, "run.log")
            log = open(log_file).read() if os.path.exists(log_file) else ""
            check("suspension.replay." + side, p.returncode == 0 and "all identical" in log,
                  f"exit {p.returncode}; " + next((l for l in log.splitlines() if "replay:" in l), "no replay line"))

# tests/foundation/all_cases.sh leaves the case to this script: it must have run here as shipped.
with open(os.path.join(src, "tests", "foundation", "all_cases.sh")) as f:
    listed = re.search(r"checked_by_suspension=\(([^)]*)\)", f.read())
check("all_cases.checked_by_suspension_ran_here",
      bool(listed) and listed.group(1).split() == ["rbc_suspension_small"] and s is not None,
      "all_cases.sh leaves rbc_suspension_small to this script, which ran it as shipped")

if failures:
    print("\n".join(["", "FAILED:"] + failures))
    sys.exit(1)

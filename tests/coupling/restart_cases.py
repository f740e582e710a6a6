#!/usr/bin/python3
"""Checkpoint and restart of physical coupled runs (issue 16).

Usage: restart_cases.py SOURCE_DIR BINARY_DIR [kill|refuse|disk-full] [--seed N]

kill       For each reduced scene (a membrane, a tetrahedral solid, rigid bodies with near contact,
           the iterated scheme, a sphere between Lees-Edwards faces): run it uninterrupted; run it
           again, kill -9 one process (the fluid, the solid or the orchestrator, each once, the
           fourth scene SIGTERM to the orchestrator instead, the fifth a random one of the three,
           at a random time after the first checkpoint), then `lbfea run CASE --restart RUN`; the restarted run must end
           bit-identical to the uninterrupted one: every output step's fields and surfaces (every dataset),
           particles.csv, both XDMF series and every summary metric but the timings.
refuse     A truncated, a corrupted and a mismatched checkpoint are refused with exit 2 and a
           message naming the file, before anything in the run folder changes.
disk-full  On a small tmpfs: a run that will not fit is refused at its start (exit 2); a run whose
           disk another writer fills stops at its next checkpoint with a message saying the
           previous checkpoint is kept, and that one is complete (its solver's check takes it).
           Skipped (exit 77, a "SKIP:" line) where tmpfs cannot be mounted.
The seed (random kill times and targets) is printed; --seed repeats a run.
"""
import filecmp
import glob
import json
import os
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import h5py
import numpy as np

src, build = sys.argv[1], sys.argv[2]
mode = sys.argv[3] if len(sys.argv) > 3 else "kill"
seed = int(sys.argv[sys.argv.index("--seed") + 1]) if "--seed" in sys.argv else int(time.time())
lbfea = os.path.join(build, "bin", "lbfea")
env = dict(os.environ, OMP_WAIT_POLICY="PASSIVE", OMP_NUM_THREADS="1")
failures = []

# name, case, --set overrides (reduced: a few seconds each), checkpoint every N steps
SCENES = [
    ("membrane", "inflated_sphere", ["run.steps=120"], 30),
    ("solid_tetrahedra", "settling_sphere",
     ["run.steps=800", 'solid.type.kind="solid"', "solid.type.E=200.0", "solid.type.rho=10.0",
      'solid.verify="none"',
      "fluid.nz=48", "solid.particle.position=[12.0,12.0,24.0]"], 200),
    ("rigid_near_contact", "head_on_collision", ["run.steps=200"], 50),
    ("iterated_scheme", "capsule_shear", ['coupling.scheme="iterated"', "run.steps=80"], 20),
    # Lees-Edwards faces: their offset gammadot ny t is the solver's time, which the populations'
    # checkpoint carries; the restarted images must be where the uninterrupted run has them. The
    # sphere straddles y_high (its image seen from the bottom layers, the faces' mass correction
    # and its books in the checkpoint).
    ("lees_edwards", "sphere_stresslet_unbounded", ["run.steps=300", "fluid.nx=24", "fluid.ny=24",
                                                    "fluid.nz=24", "solid.type.radius=4.0",
                                                    "solid.particle.position=[12.0,23.0,12.0]"], 75),
]
# Figures a restart need not reproduce: timings, and what one process's caches did (the near-contact
# candidate lists are built again after a restart: near_contact.candidate_lists_this_process).
TIMING = ("seconds", "mlups", "wall", "wait", "this_process")


def check(name, ok, text):
    print(("ok   " if ok else "FAIL ") + name + ": " + text, flush=True)
    if not ok:
        failures.append(name)


def command(case, sets, *extra):
    cmd = [lbfea, "run", os.path.join(src, "cases", case + ".toml"), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    return cmd + list(extra)


def run(case, sets, *extra):
    return subprocess.run(command(case, sets, *extra), env=env, capture_output=True, text=True,
                          timeout=300)


def children(pid):
    """{program name: pid} of pid's children."""
    out = {}
    for stat in glob.glob("/proc/[0-9]*/stat"):
        try:
            with open(stat) as f:
                fields = f.read().rsplit(")", 1)[1].split()
            if int(fields[1]) == pid:
                with open(os.path.dirname(stat) + "/comm") as f:
                    out[f.read().strip()] = int(os.path.basename(os.path.dirname(stat)))
        except (OSError, IndexError, ValueError):
            pass
    return out


def alive(pid):
    try:
        os.kill(pid, 0)
        return True
    except OSError:
        return False


def checkpoints_written(run_dir):
    n = 0
    for side in ("fluid", "solid"):
        try:
            with open(os.path.join(run_dir, side, "run.log")) as f:
                n += f.read().count(": checkpoint at step")
        except OSError:
            pass
    return n


def killed_run(case, sets, out, target, rng, span):
    """Starts the run, kills `target` with SIGKILL at a random time within `span` seconds after both
    solvers wrote their first checkpoint; returns None if the run ended first."""
    p = subprocess.Popen(command(case, sets, "--out", out), env=env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    kids = {}
    while p.poll() is None and checkpoints_written(out) < 2:
        kids = children(p.pid) or kids
        time.sleep(0.01)
    time.sleep(rng.uniform(0.0, span))
    kids = children(p.pid) or kids
    if p.poll() is not None:
        return None
    victim = p.pid if target in ("orchestrator", "SIGTERM") else kids.get("lbfea-" + target)
    if victim is None:
        return None
    # SIGTERM to lbfea asks both solvers to checkpoint at one step and stop (exit 0, interrupted).
    os.kill(victim, signal.SIGTERM if target == "SIGTERM" else signal.SIGKILL)
    p.wait(timeout=120)
    for pid in kids.values():  # the solvers of a killed orchestrator stop on their own
        deadline = time.time() + 60
        while alive(pid) and time.time() < deadline:
            time.sleep(0.05)
    return True


def datasets(path):
    with h5py.File(path, "r") as f:
        return {k: np.asarray(f[k]) for k in f.keys()}


def same_h5(a, b):
    da, db = datasets(a), datasets(b)
    return da.keys() == db.keys() and all(
        da[k].dtype == db[k].dtype and da[k].shape == db[k].shape and
        da[k].tobytes() == db[k].tobytes() for k in da)


def flat(d, prefix=""):
    if isinstance(d, dict):
        out = {}
        for k, v in d.items():
            out.update(flat(v, prefix + "." + k))
        return out
    return {prefix: d}


def compare_runs(name, full, restarted, steps):
    diffs = []
    # Every output step of the uninterrupted run (the last included), field by field.
    outputs = sorted(glob.glob(os.path.join(full, "fluid", "fields_*.h5")) +
                     glob.glob(os.path.join(full, "solid", "surfaces_*.h5")))
    for side, pattern in (("fluid", "fields_%08d.h5"), ("solid", "surfaces_%08d.h5")):
        if os.path.join(full, side, pattern % steps) not in outputs:
            diffs.append(side + "/" + pattern % steps + " (missing)")
    for a in outputs:
        b = os.path.join(restarted, os.path.relpath(a, full))
        if not os.path.exists(b) or not same_h5(a, b):
            diffs.append(os.path.relpath(a, full))
    for rel in ("fluid/fields.xmf", "solid/surfaces.xmf", "solid/particles.csv"):
        if not filecmp.cmp(os.path.join(full, rel), os.path.join(restarted, rel), shallow=False):
            diffs.append(rel)
    sa = json.load(open(os.path.join(full, "summary.json")))
    sb = json.load(open(os.path.join(restarted, "summary.json")))
    fa, fb = flat(sa), flat(sb)
    compared = [k for k in fa if not any(t in k.lower() for t in TIMING)]
    diffs += [k for k in sorted(set(fa) | set(fb))
              if not any(t in k.lower() for t in TIMING) and fa.get(k) != fb.get(k)]
    return diffs, len(compared)


def kill_mode(tmp, rng):
    targets = ["fluid", "solid", "orchestrator"]
    rng.shuffle(targets)
    targets.append("SIGTERM")  # the fourth scene: a clean stop of the orchestrator
    targets.append(rng.choice(["fluid", "solid", "orchestrator"]))  # the fifth: any one
    # Field and surface output between checkpoints too: the restarted run resumes the XDMF series
    # of its checkpoint and rewrites the files the killed run wrote after it.
    interval = {"membrane": 20, "solid_tetrahedra": 100, "rigid_near_contact": 25, "lees_edwards": 50}
    for i, (name, case, sets, every) in enumerate(SCENES):
        sets = sets + ["run.checkpoint_steps=%d" % every]
        if name in interval:
            sets.append("output.interval=%d" % interval[name])
        steps = int([s for s in sets if s.startswith("run.steps=")][0].split("=")[1])
        full = os.path.join(tmp, name + "-full")
        # The uninterrupted run, timed from its first checkpoint to its end: the kill falls in
        # the first 70 % of that span.
        p = subprocess.Popen(command(case, sets, "--out", full), env=env,
                             stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        while p.poll() is None and checkpoints_written(full) < 2:
            time.sleep(0.005)
        t_first = time.time()
        err = p.communicate(timeout=300)[1]
        span = time.time() - t_first
        if p.returncode != 0:
            check(name, False, "the uninterrupted run failed (%d): %s" % (p.returncode, err[-800:]))
            continue
        target = targets[i]
        stopped = os.path.join(tmp, name + "-killed")
        # The machine's load may change between the two runs: a run that ended before its kill
        # is tried again with the kill sooner (0.3 of the window each time), up to three times.
        for attempt in range(3):
            shutil.rmtree(stopped, ignore_errors=True)
            if killed_run(case, sets, stopped, target, rng, 0.7 * span * 0.3 ** attempt) is not None:
                break
        else:
            check(name, False, "the run ended before the %s could be killed, three times; lengthen it"
                  % target)
            continue
        if target == "SIGTERM":
            status = json.load(open(os.path.join(stopped, "summary.json"))).get("status")
            if status != "interrupted":
                check(name, False, "SIGTERM to lbfea ended with status %s, not interrupted" % status)
                continue
        with open(os.path.join(stopped, "solid", "run.log")) as f:
            last = [l for l in f if ": checkpoint at step" in l][-1].split("step ")[1].split()[0]
        # Without their orchestrator the solvers run on while messages flow (they notice it gone
        # when they wait), so theirs may be the end's checkpoint; a solver must die mid-run.
        if int(last) >= steps and target != "orchestrator":
            check(name, False, "the %s was killed after the run's end; lengthen it" % target)
            continue
        r = run(case, sets, "--restart", stopped)
        if r.returncode != 0:
            check(name, False, "the restart failed (%d): %s" % (r.returncode, r.stderr[-800:]))
            continue
        diffs, n = compare_runs(name, full, stopped, steps)
        how = "lbfea got SIGTERM and both checkpointed" if target == "SIGTERM" else \
            target + " killed (kill -9) after its checkpoint"
        check(name, not diffs,
              "%s at step %s of %d, restarted: %s" %
              (how, last, steps, "bit-identical (%d field and surface files, particles.csv, XDMF, %d "
               "summary values)" % (len(glob.glob(os.path.join(full, "*", "*_*.h5"))), n) if not diffs else "differs in " + ", ".join(diffs[:8])))


def refuse_mode(tmp):
    name, case, sets, every = SCENES[0]
    sets = sets + ["run.checkpoint_steps=%d" % every, "run.steps=80"]
    base = os.path.join(tmp, "base")
    r = run(case, sets, "--out", base)
    if r.returncode != 0:
        check("refuse", False, "the run failed (%d): %s" % (r.returncode, r.stderr[-800:]))
        return

    def attempt(label, damage, extra_sets=(), expect="", side="fluid"):
        d = os.path.join(tmp, label)
        shutil.copytree(base, d)
        newest = max(glob.glob(os.path.join(d, side, "checkpoint_*.lbck")), key=os.path.getmtime)
        damage(newest)
        before = {p: open(p, "rb").read() for p in glob.glob(os.path.join(d, "**", "*"),
                                                             recursive=True) if os.path.isfile(p)}
        r = run(case, list(sets) + list(extra_sets), "--restart", d)
        after = {p: open(p, "rb").read() for p in before}
        named = newest in r.stderr
        check("refuse." + label, r.returncode == 2 and named and expect in r.stderr and before == after,
              "exit %d, %s the file, %s; run folder %s: %s" %
              (r.returncode, "names" if named else "does NOT name",
               "says '%s'" % expect if expect in r.stderr else "MISSING '%s'" % expect,
               "untouched" if before == after else "CHANGED", r.stderr.strip().splitlines()[-1]
               if r.stderr.strip() else "(no message)"))
        return d, newest

    def truncate(p):
        size = os.path.getsize(p)
        with open(p, "r+b") as f:
            f.truncate(size // 2)

    def truncate_header(p):
        with open(p, "r+b") as f:
            f.truncate(40)

    def flip(p):
        size = os.path.getsize(p)
        with open(p, "r+b") as f:
            f.seek(size // 3)
            b = f.read(1)
            f.seek(size // 3)
            f.write(bytes([b[0] ^ 0x10]))

    attempt("truncated", truncate, expect="truncated")
    attempt("truncated_header", truncate_header, expect="truncated or corrupted header")
    d, bad = attempt("corrupted", flip, expect="checksum", side="solid")
    # What the message says to do works: without the bad file the other set restarts the run.
    os.remove(bad)
    r = run(case, sets, "--restart", d)
    froms = [int(l.rsplit("at step ", 1)[1]) for l in r.stderr.splitlines() if "restarted from" in l]
    check("refuse.older_set_restarts", r.returncode == 0 and len(froms) == 2 and
          froms[0] == froms[1] < 80, "exit %d after deleting %s: both solvers restarted at step %s" %
          (r.returncode, os.path.basename(bad), froms))
    attempt("other_case", lambda p: None, ["fluid.tau=0.9"], expect="another case")


def disk_full_mode(tmp):
    mnt = os.path.join(tmp, "small")
    os.makedirs(mnt)
    # 20 MiB: room for the membrane scene's plan (16 MiB: its fields, two fluid checkpoints of
    # 7.2 MiB at 32^3, the solid's files) and not for one with ten times the field output.
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=20m", "tmpfs", mnt], capture_output=True,
                       text=True)
    if r.returncode != 0:
        print("SKIP: coupling.restart_disk-full: cannot mount a tmpfs here (%s), so a full disk "
              "was not tried" % r.stderr.strip())
        sys.exit(77)
    try:
        name, case, sets, every = SCENES[0]
        sets = sets + ["run.checkpoint_steps=%d" % every]
        # 1. A run that will not fit is refused at its start (exit 2), before any step.
        out = os.path.join(mnt, "refused")
        r = run(case, sets + ["output.interval=10"], "--out", out)
        msg = [l for l in r.stderr.splitlines() if "error" in l and "will write about" in l]
        written = glob.glob(os.path.join(out, "*", "checkpoint_*"))
        check("disk_full.refused_at_start", r.returncode == 2 and bool(msg) and not written,
              "exit %d, %s; %s" % (r.returncode, msg[0].strip() if msg else r.stderr[-400:],
                                   "nothing run" if not written else "checkpoints written"))
        shutil.rmtree(out)
        # 2. The disk fills while it runs (another writer): the next checkpoint fails cleanly.
        out = os.path.join(mnt, "run")
        p = subprocess.Popen(command(case, sets, "--out", out), env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.PIPE, text=True)
        while p.poll() is None and checkpoints_written(out) < 1:
            time.sleep(0.005)
        st = os.statvfs(mnt)
        try:  # leave 2 MiB: less than the next fluid checkpoint
            with open(os.path.join(mnt, "filler"), "wb") as f:
                f.write(b"\0" * max(0, st.f_bavail * st.f_frsize - (2 << 20)))
        except OSError:
            pass  # the run wrote meanwhile: the disk is full all the same
        try:
            err = p.communicate(timeout=120)[1]
        finally:
            if p.poll() is None:
                p.kill()
                p.wait()
        msg = [l for l in err.splitlines() if "cannot write the checkpoint" in l]
        check("disk_full.stops", p.returncode != 0 and bool(msg) and "No space left" in msg[0] and
              "is kept" in msg[0], "exit %d: %s" % (p.returncode, msg[0] if msg else err[-600:]))
        leftovers = glob.glob(os.path.join(out, "*", "*.lbck.tmp"))
        check("disk_full.no_temporary", not leftovers,
              "checkpoint temporaries left: %s" % (leftovers or "none"))
        # The kept checkpoint is complete: its solver's own check (header, case, checksum) takes it.
        kept = msg[0].split("the previous checkpoint ")[1].split(" (step")[0] if msg and \
            "the previous checkpoint " in msg[0] else ""
        solver = "lbfea-fluid" if "/fluid/" in kept else "lbfea-solid"
        cmd = [os.path.join(build, "bin", solver), os.path.join(src, "cases", case + ".toml"),
               "--check", "--restart", kept]
        for s in sets:
            cmd += ["--set", s]
        c = subprocess.run(cmd, env=env, capture_output=True, text=True)
        check("disk_full.previous_kept", bool(kept) and c.returncode == 0,
              "%s accepted by %s --check (exit %d) %s" % (kept or "(none named)", solver,
                                                          c.returncode, c.stderr.strip()[-300:]))
    finally:
        subprocess.run(["umount", mnt])


print("restart_cases.py %s, seed %d" % (mode, seed), flush=True)
with tempfile.TemporaryDirectory(prefix="lbfea-restart-") as tmp:
    if mode == "kill":
        kill_mode(tmp, random.Random(seed))
    elif mode == "refuse":
        refuse_mode(tmp)
    else:
        disk_full_mode(tmp)
print("%d failed" % len(failures))
sys.exit(1 if failures else 0)

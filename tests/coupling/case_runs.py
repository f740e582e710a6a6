"""Running a case through the orchestrator for the coupled check scripts (paper_cases.py,
suspension_check.py): the summary of a run that ended ok, or None with the reason appended to
`failures`."""
import json
import os
import subprocess


def run_case(lbfea, case_file, out, extra, failures, label, timeout=600):
    cmd = [lbfea, "run", case_file, "--quiet", "--out", out, *extra]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    try:
        with open(os.path.join(out, "summary.json")) as f:
            s = json.load(f)
    except (OSError, ValueError):
        s = {"status": "no summary.json"}
    if p.returncode != 0 or s.get("status") != "ok":
        failures.append(f"{label}: exit {p.returncode}, status {s.get('status')}\n{p.stderr[-2000:]}")
        return None
    return s

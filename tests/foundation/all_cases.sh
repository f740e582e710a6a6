#!/usr/bin/env bash
# Every case file in cases/ runs as shipped and writes summary.json with status "ok" (the brief's
# rule for cases/). Each case must start with a comment saying what it checks.
# The cases in checked_elsewhere are run as shipped, and their stated figures checked, by
# tests/coupling/paper_cases.py, and those in checked_by_suspension by suspension_check.py (each
# fails if it no longer runs its cases as shipped): running them here too would only repeat about
# three minutes of CI. They still get the comment check.
set -u
checked_elsewhere=(capsule_shear inflated_sphere sphere_stresslet sphere_stresslet_unbounded cubic_array_viscosity
                   capsule_shear_unbounded stability_plate pair_passing pair_passing_capsules
                   settling_sphere rbc_wheel_shear)
checked_by_suspension=(rbc_suspension_small)
src=${1:?usage: all_cases.sh SOURCE_DIR BINARY_DIR}
bin=${2:?usage: all_cases.sh SOURCE_DIR BINARY_DIR}
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
export OMP_WAIT_POLICY=PASSIVE
fail=0
for c in "$src"/cases/*.toml; do
  name=$(basename "$c" .toml)
  if ! head -n 1 "$c" | grep -q '^#'; then
    echo "FAIL $name: the case does not open with a comment saying what it checks"; fail=1; continue
  fi
  if [[ " ${checked_elsewhere[*]} " == *" $name "* ]]; then
    printf 'ok   %-28s (run as shipped by tests/coupling/paper_cases.py)\n' "$name"; continue
  fi
  if [[ " ${checked_by_suspension[*]} " == *" $name "* ]]; then
    printf 'ok   %-28s (run as shipped by tests/coupling/suspension_check.py)\n' "$name"; continue
  fi
  start=$(date +%s%N)
  "$bin/bin/lbfea" run "$c" --quiet --out "$out/$name" >"$out/$name.log" 2>&1
  rc=$?
  ms=$(( ($(date +%s%N) - start) / 1000000 ))
  secs="$((ms / 1000)).$(printf %03d $((ms % 1000)))"
  status=$(/usr/bin/python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['status'])" "$out/$name/summary.json" 2>/dev/null)
  if [ $rc -ne 0 ] || [ "$status" != "ok" ]; then
    echo "FAIL $name: exit $rc, status '${status:-no summary.json}' (${secs}s)"; tail -n 5 "$out/$name.log"; fail=1
  else
    printf 'ok   %-28s %8s s\n' "$name" "$secs"
  fi
done
exit $fail

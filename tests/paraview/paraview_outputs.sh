#!/usr/bin/env bash
# ParaView opens what lbfea writes (issue 17): runs a coupled capsule, two fluid-only cases (a 3D
# channel and the 2D Taylor-Green vortex, nz = 1) and a prescribed particle, each a few output steps
# long, then opens every .xmf of every run folder with ParaView's readers through pvpython
# (check_outputs.py: every array, its components and tuples, its values against the HDF5 files, at
# every time step, with the legacy and the XDMF3 readers).
# Needs Debian's paraview and python3-paraview (.ci/run installs them). Without pvpython the test
# is skipped with exit 77 (CTest's SKIP_RETURN_CODE) and says so on a line starting with "SKIP:",
# which scripts/test repeats in its summary. LBFEA_PVPYTHON names another pvpython.
#   paraview_outputs.sh SOURCE_DIR BINARY_DIR [KEEP_DIR]
set -u
src=${1:?usage: paraview_outputs.sh SOURCE_DIR BINARY_DIR [KEEP_DIR]}
bin=${2:?usage: paraview_outputs.sh SOURCE_DIR BINARY_DIR [KEEP_DIR]}
pvpython=${LBFEA_PVPYTHON:-pvpython}  # another ParaView's pvpython, e.g. from its own install
if ! command -v "$pvpython" >/dev/null 2>&1; then
  echo "SKIP: paraview.outputs: $pvpython not found, so nothing checked that ParaView opens the output;" \
    "install it with: apt-get install --no-install-recommends paraview python3-paraview"
  exit 77
fi
if [ -n "${3:-}" ]; then
  out=$3
  rm -rf "$out" && mkdir -p "$out"
else
  out=$(mktemp -d)
  trap 'rm -rf "$out"' EXIT
fi
export OMP_WAIT_POLICY=PASSIVE
fail=0
# name case overrides...: 40 steps, an output every 10 (5 steps in each series, the last included)
runs=(
  "capsule capsule_shear"
  "channel poiseuille"
  "vortex2d taylor_green"
  "membrane membrane_translating"
)
for r in "${runs[@]}"; do
  read -r name case <<<"$r"
  if ! "$bin/bin/lbfea" run "$src/cases/$case.toml" --quiet --out "$out/$name" --steps 40 \
    --set output.interval=10 >"$out/$name.log" 2>&1; then
    echo "FAIL $name: lbfea run cases/$case.toml exited non-zero"; tail -n 5 "$out/$name.log"; fail=1
  fi
done
mapfile -t series < <(cd "$out" && find . -name '*.xmf' -printf '%P\n' | sort)
echo "series: ${series[*]}"
# Each kind of output at least once: fields, solid surfaces, prescribed-particle surfaces.
for want in capsule/fluid/fields.xmf capsule/solid/surfaces.xmf channel/fields.xmf \
  membrane/fields.xmf membrane/particles.xmf; do
  [ -f "$out/$want" ] || { echo "FAIL: no $want"; fail=1; }
done
(cd "$out" && "$pvpython" "$src/tests/paraview/check_outputs.py" "${series[@]}") || fail=1
exit $fail

#!/usr/bin/env bash
# scripts/render makes a picture (issue 17): renders a short coupled capsule run and a
# prescribed-particle run, and checks each PNG has the size asked for and shows something (many
# colours, most pixels not background). Skipped with exit 77, on a line starting with "SKIP:",
# where pvbatch or (without a display) Xvfb is absent.
#   render_test.sh SOURCE_DIR BINARY_DIR
set -u
src=${1:?usage: render_test.sh SOURCE_DIR BINARY_DIR}
bin=${2:?usage: render_test.sh SOURCE_DIR BINARY_DIR}
for tool in pvbatch pvpython; do
  if ! command -v "$tool" >/dev/null 2>&1; then
    echo "SKIP: paraview.render: $tool not found, so scripts/render was not tried;" \
      "install it with: apt-get install --no-install-recommends paraview python3-paraview xvfb"
    exit 77
  fi
done
if [ -z "${DISPLAY:-}" ] && ! command -v Xvfb >/dev/null 2>&1; then
  echo "SKIP: paraview.render: no display and no Xvfb, so scripts/render was not tried;" \
    "install it with: apt-get install --no-install-recommends xvfb"
  exit 77
fi
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
export OMP_WAIT_POLICY=PASSIVE
fail=0
for r in "capsule capsule_shear" "membrane membrane_translating"; do
  read -r name case <<<"$r"
  if ! "$bin/bin/lbfea" run "$src/cases/$case.toml" --quiet --out "$out/$name" --steps 40 \
    --set output.interval=20 >"$out/$name.log" 2>&1; then
    echo "FAIL $name: lbfea run cases/$case.toml exited non-zero"; tail -n 5 "$out/$name.log"; fail=1
    continue
  fi
  if ! "$src/scripts/render" "$out/$name" --out "$out/$name.png" --size 600x400 >"$out/$name.render.log" 2>&1; then
    echo "FAIL $name: scripts/render exited non-zero"; tail -n 20 "$out/$name.render.log"; fail=1
  fi
done
# Many colours (the speed's colour map, the shaded surface) and little background: a picture, not
# an empty or black frame.
cat >"$out/look.py" <<'PY'
import sys
import numpy as np
from vtkmodules.vtkIOImage import vtkPNGReader
from vtkmodules.util.numpy_support import vtk_to_numpy
bad = 0
for path in sys.argv[1:]:
    r = vtkPNGReader()
    r.SetFileName(path)
    r.Update()
    img = r.GetOutput()
    w, h, _ = img.GetDimensions()
    px = vtk_to_numpy(img.GetPointData().GetScalars())[:, :3]
    colours = len(np.unique(px, axis=0))
    drawn = float(np.mean(np.any(px < 250, axis=1)))
    ok = (w, h) == (600, 400) and colours > 200 and drawn > 0.2
    print(f"{'ok  ' if ok else 'FAIL'} {path.rsplit('/', 1)[-1]}: {w}x{h}, {colours} colours, "
          f"{100 * drawn:.0f} % drawn (want 600x400, > 200, > 20 %)")
    bad += not ok
sys.exit(1 if bad else 0)
PY
pngs=()
for p in "$out"/capsule.png "$out"/membrane.png; do
  if [ -f "$p" ]; then pngs+=("$p"); else echo "FAIL: no $(basename "$p")"; fail=1; fi
done
[ ${#pngs[@]} -eq 0 ] || pvpython "$out/look.py" "${pngs[@]}" || fail=1
exit $fail

#!/usr/bin/env bash
# Guards the design's one hard boundary: fluid_lbm and solid_fea never include each other, and
# neither reaches into coupling_protocol's private detail/ folders or Boost.Interprocess directly.
set -u
root=${1:?usage: layout_boundaries.sh REPO_ROOT}
fail=0
check() {  # check DIR PATTERN WHAT
  local hits
  hits=$(grep -rnE "$2" "$root/$1" --include='*.hpp' --include='*.cpp' --include='*.h' 2>/dev/null)
  if [ -n "$hits" ]; then echo "$1 must not include $3:"; echo "$hits"; fail=1; fi
}
check fluid_lbm '#include *["<]solid_fea/' 'solid_fea'
check solid_fea '#include *["<]fluid_lbm/' 'fluid_lbm'
check fluid_lbm '#include *["<](coupling_protocol/.*detail/|boost/interprocess)' "coupling_protocol's private parts"
check solid_fea '#include *["<](coupling_protocol/.*detail/|boost/interprocess)' "coupling_protocol's private parts"
[ $fail -eq 0 ] && echo "layout boundaries hold"
exit $fail

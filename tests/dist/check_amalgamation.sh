#!/bin/sh
# Checks the single-file distribution: generates BUILD/dist, compiles drape.c alone with
# -std=c99 -pedantic -Wall -Wextra -Werror (float and double, with CC and, when present, the
# other of gcc/clang), compiles drape.h as C++11, builds drape-run from the amalgamation and
# compares its --dump with the normal build's BUILD/drape-run, byte for byte.
#   sh tests/dist/check_amalgamation.sh BUILD      (run from the repository root; CC, CXX honoured)
set -eu

build=${1:-build}
cc=${CC:-cc}
cxx=${CXX:-c++}
work="$build/amalgamation"
dist="$build/dist"
strict="-std=c99 -pedantic -Wall -Wextra -Werror"
# The project's warning set (Makefile WARN), -Wshadow included: the adapters call the handle
# surface_id, so nothing in the one translation unit shadows the core's private typedef surface.
project_warn="-Wall -Wextra -pedantic -Wmissing-prototypes -Wstrict-prototypes -Wshadow -Wconversion -Wdouble-promotion -Wno-sign-conversion -Werror"
fp="-ffp-contract=off -fno-math-errno"

sh tests/dist/amalgamate.sh "$dist"
rm -rf "$work" && mkdir -p "$work/include/drape"

# CC, then gcc and clang where installed and not the same program as CC.
compilers="$cc"
cc_path=$(readlink -f "$(command -v "$cc" 2>/dev/null || echo "$cc")")
for other in gcc clang; do
  if command -v "$other" >/dev/null 2>&1 && [ "$(readlink -f "$(command -v "$other")")" != "$cc_path" ]; then
    compilers="$compilers $other"
  fi
done
checked=0
for compiler in $compilers; do
  for precision in "" "-DDRAPE_DOUBLE"; do
    $compiler $strict $precision -c "$dist/drape.c" -o "$work/strict.o"
    $compiler -std=c99 -O2 $project_warn $fp $precision -c "$dist/drape.c" -o "$work/warn.o"
    checked=$((checked + 1))
  done
done
echo "check-amalgamation: $dist/drape.c compiles alone ($strict; and the project's warnings) with: $compilers, float and double"

printf '#include "drape.h"\nint drape_cxx_check();\nint drape_cxx_check() { return drape_version() > 0 ? 0 : 1; }\n' > "$work/cxx_check.cpp"
if command -v "$cxx" >/dev/null 2>&1; then
  $cxx -std=c++11 -pedantic -Wall -Wextra -Werror -I"$dist" -c "$work/cxx_check.cpp" -o "$work/cxx_check.o"
  echo "check-amalgamation: $dist/drape.h compiles as C++11"
fi

# drape-run from the amalgamation: the samples include <drape/...>, which these shims send to dist/drape.h.
for h in include/drape/*.h; do
  printf '#include <drape.h>\n' > "$work/include/drape/${h##*/}"
done
sample_flags="-std=c99 -O2 -g $fp -D_POSIX_C_SOURCE=200809L -I$work/include -I$dist -Isamples/common"
$cc -std=c99 -O2 -g $fp -fPIC -c "$dist/drape.c" -o "$work/drape.o"
objects="$work/drape.o"
for src in samples/common/*.c samples/drape-run/*.c; do
  obj="$work/$(echo "$src" | tr '/' '_').o"
  $cc $sample_flags -c "$src" -o "$obj"
  objects="$objects $obj"
done
$cc -o "$work/drape-run" $objects -lm -lpthread

[ -x "$build/drape-run" ] || { echo "check-amalgamation: $build/drape-run is missing (make BUILD=$build first)"; exit 1; }
passed=0
failed=0
for case in "samples/scenes/flag8.json 500" "samples/scenes/flag.json 200" "samples/scenes/crumpled.json 20"; do
  set -- $case
  name=$(basename "$1" .json)
  "$build/drape-run" "$1" --iterations "$2" --quiet --dump "$work/$name.normal.csv" > /dev/null
  "$work/drape-run" "$1" --iterations "$2" --quiet --dump "$work/$name.amalgamated.csv" > /dev/null
  if cmp -s "$work/$name.normal.csv" "$work/$name.amalgamated.csv"; then
    passed=$((passed + 1))
    echo "check-amalgamation: $name, $2 iterations: --dump identical ($(wc -l < "$work/$name.normal.csv") lines)"
  else
    failed=$((failed + 1))
    echo "check-amalgamation: $name, $2 iterations: --dump DIFFERS from the normal build"
    diff "$work/$name.normal.csv" "$work/$name.amalgamated.csv" | head -5
  fi
done
echo "amalgamation: $((passed + checked)) passed, $failed failed"
[ "$failed" = 0 ]

#!/usr/bin/env bash
# The install test (ctest Install.DownstreamFindPackageBuildsAndRuns): installs the build tree into a
# fresh prefix with `cmake --install`, checks what landed there (tools, man pages, headers, library,
# package config), builds tests/downstream against it with find_package(mmm), and runs the result
# on a sample library, whose counts must be mmm-info's.
# Usage: check.sh BUILD_DIR WORK_DIR [FLAGS]; FLAGS (the sanitizer build's -fsanitize=...) compile and
# link the downstream project too, as the libraries it links were built with them.
set -euo pipefail
build=$1 work=$2 flags=${3:-}
src=$(cd "$(dirname "$0")" && pwd)
rm -rf "$work" && mkdir -p "$work"
prefix=$work/prefix
cmake --install "$build" --prefix "$prefix" >/dev/null
for t in mmm-star mmm-frontier mmm-cluster mmm-viewpoint mmm-merge mmm-plan mmm-info mmm-export mmm-world mmm-sim mmm-render; do
  [ -x "$prefix/bin/$t" ] || { echo "check.sh: $t not installed" >&2; exit 1; }
  [ -s "$prefix/share/man/man1/$t.1" ] || { echo "check.sh: man page of $t not installed" >&2; exit 1; }
done
[ -e "$prefix/include/mmm/frontier/environment_library.hpp" ] || { echo "check.sh: headers not installed" >&2; exit 1; }
for f in libmmm_frontier.a mmmConfig.cmake mmmConfigVersion.cmake mmmTargets.cmake; do
  [ -n "$(find "$prefix" -name "$f")" ] || { echo "check.sh: $f not installed" >&2; exit 1; }
done
cmake -S "$src" -B "$work/build" -DCMAKE_PREFIX_PATH="$prefix" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="$flags" >/dev/null
cmake --build "$work/build" -j2 >/dev/null
sample=$src/../../formats/samples/library.mmm
got=$("$work/build/count_frontiers" "$sample")
want=$("$prefix/bin/mmm-info" --json "$sample" | python3 -c 'import json,sys; c=json.load(sys.stdin)["counts"]; print(c["polytopes"], c["frontiers"])')
[ "$got" = "$want" ] || { echo "check.sh: downstream read '$got', mmm-info '$want'" >&2; exit 1; }
echo "check.sh: downstream project built against $prefix and read $sample: $got (polytopes frontiers)"

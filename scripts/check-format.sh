#!/usr/bin/env bash
# Checks that every C++ source of the repository is formatted by the repository's .clang-format.
# Exits 0 when all are, 1 with the offending files listed otherwise.
set -euo pipefail
cd "$(dirname "$0")/.."
fmt="${CLANG_FORMAT:-clang-format}"
mapfile -t files < <(find include engine stages analysis bindings apps tests plugins -name '*.cpp' -o -name '*.hpp' -o -name '*.h' -o -name '*.c' | sort)
bad=()
for f in "${files[@]}"; do
  if ! "$fmt" --dry-run --Werror "$f" >/dev/null 2>&1; then bad+=("$f"); fi
done
if [ ${#bad[@]} -gt 0 ]; then
  echo "not formatted (run: $fmt -i FILE): ${bad[*]}"
  exit 1
fi
echo "all ${#files[@]} C++ files are formatted"

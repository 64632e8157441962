#!/usr/bin/env bash
# Installed, the whole program works away from the source tree: install into a scratch prefix,
# hide nothing but run from an unrelated folder, and check that the installed binary finds the
# installed plugins, robots and worlds (not the build's or the source's).
#   install_test.sh BUILD_DIR WORK_DIR
set -euo pipefail
build=$1 work=$2
rm -rf "$work" && mkdir -p "$work/elsewhere"
prefix="$work/prefix"
cmake --install "$build" --prefix "$prefix" >/dev/null
exe="$prefix/bin/tracklab"
cd "$work/elsewhere"
unset TRACKLAB_DATA_PATH TRACKLAB_PLUGIN_PATH
fail() { echo "install_test: $*" >&2; exit 1; }

# The plugins listed are the installed ones.
"$exe" controllers >controllers.txt
grep -q "$prefix/lib/tracklab/plugins/libtracklab_lacr.so" controllers.txt ||
  fail "tracklab controllers does not list the installed lacr: $(head -3 controllers.txt)"

# reproduce paper from elsewhere: the installed worlds and default profile are found.
"$exe" reproduce paper --out out --set duration=2 --no-plots >reproduce.txt 2>&1 ||
  fail "reproduce paper failed: $(tail -5 reproduce.txt)"
for t in table1-square table2-square table2-circle; do
  for f in ise.csv ise.json; do [ -s "out/$t/$f" ] || fail "missing out/$t/$f"; done
done
[ -s out/report.txt ] || fail "missing out/report.txt"
[ -s out/index.html ] || fail "missing out/index.html (the report page)"
# The runs record the installed robot files, never the source tree's.
grep -q "urdf: $prefix/share/tracklab/robots/pioneer3dx/pioneer3dx.urdf" out/table1-square/lacr/run.yaml ||
  fail "run.yaml does not name the installed URDF: $(grep urdf out/table1-square/lacr/run.yaml)"

# With no data folder to be found, the error says where it looked and what to set.
mv "$prefix/share/tracklab" "$prefix/share/moved"
if "$exe" run --duration 1 --no-plots --out r2 2>err.txt; then fail "run without data succeeded"; fi
grep -q "TRACKLAB_DATA_PATH" err.txt || fail "no hint in: $(cat err.txt)"
[ ! -e r2/log.csv ] || fail "a refused run left r2/log.csv"
# ... and TRACKLAB_DATA_PATH points it at a moved data folder.
TRACKLAB_DATA_PATH="$prefix/share/moved" "$exe" run --duration 1 --no-plots --out r3 >/dev/null
[ -s r3/metrics.json ] || fail "TRACKLAB_DATA_PATH run wrote no metrics.json"
echo "install_test: ok"

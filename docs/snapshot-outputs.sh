#!/usr/bin/env bash
# Every command's output on the mini fixture, in every format, into one folder, so that a
# refactor can be checked to change nothing:
#
#   git stash; cargo build --release; docs/snapshot-outputs.sh target/release/bengal-hp /tmp/before
#   git stash pop; cargo build --release; docs/snapshot-outputs.sh target/release/bengal-hp /tmp/after
#   diff -r /tmp/before /tmp/after && echo identical
#
# Per run NAME: NAME.out (stdout), NAME.err (stderr), NAME.rc (exit code), and the files
# the command wrote under NAME.files/. Temporary paths in messages are replaced by TMP.
# Run from the repository root.
set -uo pipefail
bin=$(realpath "${1:?usage: docs/snapshot-outputs.sh BIN OUTDIR}")
out=${2:?usage: docs/snapshot-outputs.sh BIN OUTDIR}
mini=fixtures/mini/Bengal-HP_RU
rm -rf "$out"
mkdir -p "$out"
out=$(realpath "$out")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export COLUMNS=120 NO_COLOR=1 RAYON_NUM_THREADS=2

# The mini release as a zip too (same bytes every run: stored, fixed order).
(cd fixtures/mini && find Bengal-HP_RU -type f | LC_ALL=C sort | TZ=UTC zip -q -X -0 -D "$tmp/mini.zip" -@)

# snap NAME ARGS... : run the binary with ARGS; "@OUT" in ARGS is NAME's output folder.
snap() {
  local name=$1
  shift
  local files="$tmp/$name.files"
  mkdir -p "$files"
  local args=()
  for a in "$@"; do args+=("${a//@OUT/$files}"); done
  "$bin" "${args[@]}" >"$out/$name.out" 2>"$out/$name.err"
  echo $? >"$out/$name.rc"
  sed -i "s#$tmp#TMP#g" "$out/$name.out" "$out/$name.err"
  if [ -n "$(ls -A "$files")" ]; then
    cp -r "$files" "$out/$name.files"
    # Hard links and timestamps are not outputs; zip/npz bytes are.
    find "$out/$name.files" -type f -name '*.json' -exec sed -i "s#$tmp#TMP#g" {} +
    # A MAT-file's 116-byte text header carries its creation time.
    find "$out/$name.files" -type f -name '*.mat' -exec sh -c \
      'for f; do printf "%0116d" 0 | dd of="$f" bs=116 count=1 conv=notrunc status=none; done' sh {} +
  fi
}

for fmt in table json csv markdown; do
  snap "verify-$fmt" verify "$mini" --expect fixtures/mini/expected.json --format "$fmt"
  snap "verify-zip-$fmt" verify "$tmp/mini.zip" --format "$fmt"
  snap "stats-$fmt" stats "$mini" --format "$fmt"
  snap "rederive-$fmt" rederive "$mini" --format "$fmt"
  snap "eval-$fmt" eval "$mini" fixtures/eval/mini_model.csv --format "$fmt"
  snap "inspect-$fmt" inspect "$mini" --format "$fmt"
done
snap verify-deep verify "$mini" --deep --expect fixtures/mini/expected.json --format json
snap rederive-out rederive "$mini" --out @OUT/rows.csv
snap rederive-robust rederive "$mini" --solver robust --format json
snap rederive-auto rederive "$mini" --convention auto --format json
snap inspect-file inspect "$mini/train/npz_train/Ashik_Karim_(cropped)_0.npz"
snap show-one show "$mini" "Ashik_Karim_(cropped)_0" --out @OUT/one.png
snap show-grid show "$mini" --grid 6 --out @OUT/grid.png
snap stats-plot stats "$mini" --plot @OUT
snap eval-plot eval "$mini" fixtures/eval/mini_model.csv --plot @OUT
snap manifest manifest "$mini"
snap manifest-sha manifest "$mini" --format sha256sum
snap diff diff "$mini" "$tmp/mini.zip" --format json
for to in table imagefolder 300w-lp fsanet-npz; do
  snap "export-$to" export "$mini" --to "$to" --out @OUT/x
done
snap synth synth --out @OUT/s --scale mini --seed 7 --quiet
snap bad-path verify fixtures/mini/does-not-exist
echo "wrote $(ls "$out" | wc -l) entries to $out"

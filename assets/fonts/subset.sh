#!/bin/sh
# Regenerates the embedded fonts from Debian's fonts-noto-core (20201225-1):
#   apt-get install -y fonts-noto-core && pip install fonttools && sh assets/fonts/subset.sh
# Latin: Basic Latin, Latin-1, Latin Extended-A/B, Greek (Δ), general punctuation
# (… – — ‘ ’ “ ”), °, ±, ×, −, ≤, ≥ and the arrows. Bengali: the Bengali block, the
# dandas, ZWJ/ZWNJ and the dotted circle the shaper shows for a broken cluster.
# All OpenType layout features are kept (the Bengali conjuncts and vowel signs need them).
set -eu
SRC=${NOTO_DIR:-/usr/share/fonts/truetype/noto}
OUT=$(dirname "$0")
COMMON="--layout-features=* --no-hinting --desubroutinize --name-IDs=* --name-languages=* --notdef-outline --drop-tables+=DSIG"
pyftsubset "$SRC/NotoSans-Regular.ttf" $COMMON \
  --unicodes="U+0020-007E,U+00A0-024F,U+0370-03FF,U+2010-2027,U+2030-205E,U+2070-209F,U+20AC,U+2100-214F,U+2190-21FF,U+2212,U+2215,U+2248,U+2260,U+2264,U+2265,U+25CC,U+FFFD" \
  --output-file="$OUT/NotoSans-Regular-subset.ttf"
pyftsubset "$SRC/NotoSansBengali-Regular.ttf" $COMMON \
  --unicodes="U+0020,U+00A0,U+0964-0965,U+0980-09FF,U+200B-200D,U+2010-2014,U+25CC" \
  --output-file="$OUT/NotoSansBengali-Regular-subset.ttf"

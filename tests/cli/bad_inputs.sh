#!/usr/bin/env bash
# Bad input of any kind: every command exits non-zero with one line naming the problem and the file.
set -uo pipefail
eigenpack=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail=0

# expect_error "what it must say" command...
expect_error() {
  local want=$1
  shift
  if "$@" > "$tmp/out.txt" 2>&1; then
    echo "FAIL (exit 0): $*"; fail=1; return
  fi
  if ! grep -q -- "$want" "$tmp/out.txt"; then
    echo "FAIL (message): $* -> $(cat "$tmp/out.txt") (wanted: $want)"; fail=1
  fi
}

cat > "$tmp/p.json" <<'JSON'
{ "format": "eigenpack-project", "version": 1, "name": "p",
  "volume": { "phantom": { "size": 16 } },
  "view_set": { "azimuth_count": 4, "elevation_count": 2 }, "image": { "width": 16, "height": 16 },
  "bake": { "cell_size": 8 } }
JSON
"$eigenpack" bake "$tmp/p.json" -o "$tmp/good.epk" > /dev/null 2>&1 || { echo "FAIL: baking the good project"; exit 1; }

# Corrupt packs.
cp "$tmp/good.epk" "$tmp/flip.epk"
size=$(stat -c %s "$tmp/flip.epk")
python3 -c "import sys;p=sys.argv[1];b=bytearray(open(p,'rb').read());b[len(b)//2]^=0x40;open(p,'wb').write(b)" "$tmp/flip.epk"
expect_error "flip.epk: section [A-Z]*: checksum mismatch" "$eigenpack" info "$tmp/flip.epk"
expect_error "checksum" "$eigenpack" eval "$tmp/flip.epk" --views "$tmp/p.json"
head -c $((size / 2)) "$tmp/good.epk" > "$tmp/trunc.epk"
expect_error "trunc.epk" "$eigenpack" info "$tmp/trunc.epk"
expect_error "trunc.epk" "$eigenpack" extract "$tmp/trunc.epk" --view 0 -o "$tmp/x.png"
printf 'not a pack at all, just text......................................................' > "$tmp/text.epk"
expect_error "magic" "$eigenpack" info "$tmp/text.epk"
expect_error "missing.epk" "$eigenpack" info "$tmp/missing.epk"
expect_error "out of range" "$eigenpack" extract "$tmp/good.epk" --view 99 -o "$tmp/x.png"

# Bad projects.
echo '{ "format": "eigenpack-project", "version": 1, ' > "$tmp/broken.json"
expect_error "broken.json" "$eigenpack" render "$tmp/broken.json" -o "$tmp/r"
sed 's/"version": 1/"version": 99/' "$tmp/p.json" > "$tmp/future.json"
expect_error "version 99" "$eigenpack" render "$tmp/future.json" -o "$tmp/r"
sed 's/"image":/"transfer_function": { "preset": "glow" }, "image":/' "$tmp/p.json" > "$tmp/preset.json"
expect_error "glow" "$eigenpack" render "$tmp/preset.json" -o "$tmp/r"
sed 's/"cell_size": 8/"cell_size": 0/' "$tmp/p.json" > "$tmp/cell.json"
expect_error "cell_size" "$eigenpack" bake "$tmp/cell.json" -o "$tmp/c.epk"
sed 's/"phantom": { "size": 16 }/"path": "nowhere.json"/' "$tmp/p.json" > "$tmp/novol.json"
expect_error "nowhere.json" "$eigenpack" render "$tmp/novol.json" -o "$tmp/r"
# The good pack survives all of this untouched.
"$eigenpack" info "$tmp/good.epk" > /dev/null || { echo "FAIL: good pack no longer reads"; fail=1; }
exit $fail

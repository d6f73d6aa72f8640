# Shared set-up of the CLI tests (tests/cli/*.sh), sourced after `set -euo pipefail` with the
# test's arguments: $1 is the eigenpack binary. Gives $eigenpack and a scratch $tmp removed on exit.
eigenpack=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# tiny_project FILE PHANTOM_SIZE AZIMUTHS WIDTH HEIGHT BAKE_JSON [MORE_JSON]
# Writes a small Shepp-Logan project (3 elevations, ct-skin): bake settings as given, MORE_JSON
# (e.g. '"render": { "jitter": true }') added as further top-level members.
tiny_project() {
  local more=${7:+$7,}
  cat > "$1" <<JSON
{ "format": "eigenpack-project", "version": 1, "name": "tiny",
  "volume": { "phantom": { "kind": "shepp-logan", "size": $2 } },
  "transfer_function": { "preset": "ct-skin" },
  "view_set": { "azimuth_count": $3, "elevation_count": 3 },
  "image": { "width": $4, "height": $5 },
  $more "bake": $6 }
JSON
}

#!/usr/bin/env bash
# Prior search with another camera's optics: each real tetra3 frame (tests/data/real/tetra3)
# identified around a prior 0.5 deg off its pointing by `zenith attitude --optics tetra3.optics`
# alone (the nominal calibration of those optics, no --calib), its boresight within 10" of
# solve-field's WCS centre. The frames carry no site, and the prior path works in the local level
# frame: each frame is given its own UTC (the file name's) and a made-up site whose zenith is
# near solve-field's centre (latitude = Dec, longitude = RA - GMST). The prior is the frame's
# lost-in-space heading, pitch + 0.5 deg, roll at that site (solve-field gives no local attitude).
set -euo pipefail
zenith=$1
root=$(cd "$(dirname "$0")/../.." && pwd)
data=$root/tests/data/real/tetra3
if ! /usr/bin/python3 -c 'import astropy.wcs, numpy' 2>/dev/null; then
  echo "cli_prior_tetra3: skipped: /usr/bin/python3 has no astropy and numpy (tools/setup.sh)"
  exit 77
fi
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
optics=$data/tetra3.optics
"$zenith" patterns build --optics "$optics" -o "$work/tetra3.zpat" >/dev/null

# solve-field's centre of a frame (RA, Dec, deg) and the made-up site (lat, lon) at `utc`.
centre_and_site() {
  /usr/bin/python3 -W ignore - "$1" "$2" <<'PY'
import datetime, sys
from astropy.io import fits
from astropy.wcs import WCS
wcs = WCS(fits.getheader(sys.argv[1]))
ra, dec = wcs.all_pix2world([0.5 * (1024 - 1)], [0.5 * (768 - 1)], 0)
utc = datetime.datetime.fromisoformat(sys.argv[2].replace("Z", "+00:00"))
jd = utc.timestamp() / 86400.0 + 2440587.5
gmst = (280.46061837 + 360.98564736629 * (jd - 2451545.0)) % 360.0
lon = (ra[0] - gmst + 540.0) % 360.0 - 180.0
print(f"{ra[0]:.7f} {dec[0]:.7f} {dec[0]:.7f} {lon:.7f}")
PY
}

failed=0
for frame in "$data"/*.tiff; do
  name=$(basename "$frame" .tiff)
  stamp=${name%%_*}  # 2019-07-29T204726
  utc="${stamp:0:13}:${stamp:13:2}:${stamp:15:2}Z"
  read -r ra dec lat lon < <(centre_and_site "$data/$name.wcs" "$utc")
  site=(--utc "$utc" --lat "$lat" --lon "$lon" --optics "$optics" --patterns "$work/tetra3.zpat")
  "$zenith" attitude "$frame" --lost-in-space "${site[@]}" --json > "$work/lis.json" || true
  prior=$(/usr/bin/python3 -c '
import json, sys
r = json.load(open(sys.argv[1]))
assert r["valid"], r.get("error")
print("%.7f,%.7f,%.7f" % (r["heading_deg"], r["pitch_deg"] + 0.5, r["roll_deg"]))' "$work/lis.json")
  status=0
  "$zenith" attitude "$frame" "${site[@]}" --base-attitude "$prior" --json > "$work/prior.json" \
    || status=$?
  /usr/bin/python3 - "$work/prior.json" "$status" "$ra" "$dec" "$name" <<'PY' || failed=1
import json, math, sys
r = json.load(open(sys.argv[1]))
status, name = int(sys.argv[2]), sys.argv[5]
ra0, dec0 = math.radians(float(sys.argv[3])), math.radians(float(sys.argv[4]))
if status != 0 or not r["valid"]:
    print(f"{name}: no attitude (exit {status}): {r.get('error')}")
    sys.exit(1)
assert r["identification"] == "prior", r["identification"]
assert r["mounting"].startswith("nominal"), r["mounting"]
ra, dec = (math.radians(r["inertial"][k]) for k in ("boresight_ra_deg", "boresight_dec_deg"))
cos = (math.sin(dec) * math.sin(dec0) + math.cos(dec) * math.cos(dec0) * math.cos(ra - ra0))
off = math.degrees(math.acos(min(1.0, cos))) * 3600.0
print(f"{name}: prior, {r['stars_matched']} stars, focal scale {r['focal_scale']:.5f}, boresight {off:.1f}\" from solve-field's")
sys.exit(0 if off <= 10.0 else 1)
PY
done
exit $failed

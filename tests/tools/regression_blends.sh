#!/usr/bin/env bash
# The independent simulator's regression frames (tests/data/regression-2026-12, README there):
# a factory calibration from cal0-3, then every frame's attitude against the truth. blend0 and
# blend2 hold a V 6.05 star with a companion about 1 px away, which pulled the heading 130" off
# before blends were left out of the fit: now within 30" of the truth (270 deg), and the pair
# is counted in stars_excluded.blend. Prints each frame's heading and tilt errors.
set -euo pipefail
zenith=$1
data=$(cd "$(dirname "$0")/../data/regression-2026-12" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
weather=(--pressure 1013.25 --temperature 5 --humidity 0.5)

"$zenith" calibrate "$data"/cal{0,1,2,3}.fits "${weather[@]}" -o "$work/cal.zcal" --json -q \
  > "$work/calibration.json"
for f in cal0 cal1 cal2 cal3 blend0 blend2 false9; do
  # A refused frame exits 4 with its reason in the JSON; the check below says which must pass.
  "$zenith" attitude "$data/$f.fits" --calib "$work/cal.zcal" "${weather[@]}" --json \
    > "$work/$f.json" || true
done

python3 - "$work" <<'PY'
import json, math, sys
work = sys.argv[1]
cal = json.load(open(f"{work}/calibration.json"))
assert cal["valid"], cal.get("invalid_reasons")
excluded = cal["stars_excluded"]
assert set(excluded) == {"blend", "edge", "saturated", "outlier"}, excluded
print("calibration: %d stars used, excluded %s" % (cal["stars_used"], excluded))
truth = {"cal0": 0.0, "cal1": 0.0, "cal2": 0.0, "cal3": 0.0,
         "blend0": 270.0, "blend2": 270.0, "false9": 270.0}
errors = {}
for name, heading in truth.items():
    r = json.load(open(f"{work}/{name}.json"))
    if not r.get("valid"):
        print("%-7s refused: %s" % (name, r.get("error")))
        continue
    d = (r["heading_deg"] - heading + 180.0) % 360.0 - 180.0
    heading_arcsec = d * 3600.0
    # Truth pitch and roll are 0: the tilt error is the base normal's angle from the truth.
    tilt_arcsec = math.hypot(r["pitch_deg"], r["roll_deg"]) * 3600.0
    errors[name] = (heading_arcsec, tilt_arcsec)
    print("%-7s heading %+8.1f\"  tilt %6.1f\"  %2d stars, excluded %s" %
          (name, heading_arcsec, tilt_arcsec, r["stars_matched"], r["stars_excluded"]))
for name in ("blend0", "blend2"):
    assert name in errors, name + " refused"
    r = json.load(open(f"{work}/{name}.json"))
    assert r["stars_excluded"]["blend"] >= 1, (name, r["stars_excluded"])
    assert abs(errors[name][0]) <= 30.0, (name, errors[name])
    # "A few arcseconds of tilt" (README): the blend was about the boresight only.
    assert errors[name][1] <= 5.0, (name, errors[name])
PY

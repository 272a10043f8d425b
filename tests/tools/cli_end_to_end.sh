#!/usr/bin/env bash
# The zenith CLI end to end: simulate zenith frames at the seed's site and time through a
# truth camera with mounting error and distortion, calibrate from one and from four frames,
# then take the attitude of a tilted base from later frames with the stored calibration and
# compare it with the simulator's truth. Also checks the exit statuses of the CLI contract.
set -euo pipefail
zenith=$1
data=$(cd "$(dirname "$0")/data" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
site=(--lat 38.522222 --lon 121.394444 --height 50)
weather=(--pressure 1013 --temperature 5 --humidity 0.5)

times=(2011-12-14T11:53:39.343Z 2011-12-14T11:58:39.343Z 2011-12-14T12:03:39.343Z 2011-12-14T12:08:39.343Z)
for i in 0 1 2 3; do
  "$zenith" simulate -o "$work/zenith$i.fits" --utc "${times[$i]}" "${site[@]}" "${weather[@]}" \
    --camera "$data/truth_camera.json" --seed $((i + 1)) --truth "$work/zenith$i.json"
done

"$zenith" calibrate "$work/zenith0.fits" "${weather[@]}" --json -o "$work/one.zcal" > "$work/one.json"
"$zenith" calibrate "$work"/zenith{0,1,2,3}.fits "${weather[@]}" --json -o "$work/four.zcal" > "$work/four.json"

# 20 later frames from a tilted base (heading 37, pitch 2, roll -1.5 deg), 1 s apart.
tilted=()
for i in $(seq 0 19); do
  "$zenith" simulate -o "$work/tilted$i.fits" --utc "$(printf '2011-12-14T12:30:%02d.000Z' "$i")" \
    "${site[@]}" "${weather[@]}" --camera "$data/truth_camera.json" --seed $((i + 100)) \
    --base-attitude 37,2,-1.5
  tilted+=("$work/tilted$i.fits")
done
"$zenith" attitude "${tilted[@]}" "${weather[@]}" --calib "$work/four.zcal" --prior-radius 4 \
  --json > "$work/attitude.json"

python3 - "$work" <<'PY'
import json, math, sys
work = sys.argv[1]
one = json.load(open(f"{work}/one.json"))
four = json.load(open(f"{work}/four.json"))
for r in (one, four):
    assert r["valid"], r
    assert r["model"] == 14
    for key in ("a", "b", "c", "d", "e", "f", "k14", "k15", "k16", "k17", "k24", "k25", "k26", "k27"):
        assert key in r["params"], key
    for key in ("stars_used", "stars_rejected", "theta1_deg", "theta2_deg", "m", "n"):
        assert key in r, key
    assert set(r["residual_rms_arcsec"]) == {"ra", "dec"} and set(r["residual_rms_px"]) == {"x", "y"}
    star = r["stars"][0]
    for key in ("frame", "id", "x_px", "y_px", "ref_x_px", "ref_y_px", "vmag", "d_ra_arcsec", "d_dec_arcsec", "rejected"):
        assert key in star, key
assert four["frames"] == 4 and four["stars_used"] > 2 * one["stars_used"]
print(f"calibration: 1 frame {one['stars_used']} stars, rms {one['residual_rms_px']}; "
      f"4 frames {four['stars_used']} stars, rms {four['residual_rms_px']}")

att = json.load(open(f"{work}/attitude.json"))
assert len(att) == 20
arcsec = 1 / 3600
def wrap(d): return (d + 180) % 360 - 180
errs = []
for a in att:
    assert a["valid"], a
    for key in ("utc", "heading_deg", "pitch_deg", "roll_deg", "sigma_deg", "q_base_from_ned", "stars_matched", "residual_rms_arcsec"):
        assert key in a, key
    dh, dp, dr = wrap(a["heading_deg"] - 37), a["pitch_deg"] - 2, a["roll_deg"] + 1.5
    errs.append((dh / arcsec, dp / arcsec, dr / arcsec))
    print(f"attitude error: heading {dh/arcsec:7.2f}\"  pitch {dp/arcsec:6.3f}\"  roll {dr/arcsec:6.3f}\"  "
          f"sigma {a['sigma_deg']['heading']/arcsec:.2f} {a['sigma_deg']['pitch']/arcsec:.3f} {a['sigma_deg']['roll']/arcsec:.3f}")
rms = [math.sqrt(sum(e[k] ** 2 for e in errs) / len(errs)) for k in range(3)]
print(f"attitude RMS error: heading {rms[0]:.2f}\"  pitch {rms[1]:.3f}\"  roll {rms[2]:.3f}\"")
assert rms[0] < 15 and rms[1] < 1 and rms[2] < 1, rms
PY

# Exit statuses: usage error 2, unreadable input 3, no valid solution 4 (a blank frame).
set +e
"$zenith" calibrate "$work/zenith0.fits" --model 7 >/dev/null 2>&1; s_usage=$?
"$zenith" calibrate "$work/missing.fits" >/dev/null 2>&1; s_unreadable=$?
"$zenith" simulate -o "$work/blank.fits" --utc 2011-12-14T11:53:39.343Z "${site[@]}" --zero-point 0.001 >/dev/null 2>&1
"$zenith" calibrate "$work/blank.fits" --json > "$work/blank.json" 2>/dev/null; s_none=$?
set -e
echo "exit statuses: usage $s_usage, unreadable $s_unreadable, no solution $s_none"
[ "$s_usage" -eq 2 ] && [ "$s_unreadable" -eq 3 ] && [ "$s_none" -eq 4 ]
python3 -c "import json,sys; r=json.load(open(sys.argv[1])); assert r['valid'] is False and r['error'], r" "$work/blank.json"
echo "cli end to end ok"

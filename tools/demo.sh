#!/usr/bin/env bash
# The main job, simulated end to end: a factory calibration of a sensor on a level base at the
# seed paper's site and time (38d31'20" N, 121d23'40" E, 2011-12-14 11:53:39 UTC), through a
# truth camera with mounting error and lens distortion that the calibration must recover,
# followed by attitude output of the calibrated sensor on a tilted base. The calibration report
# (HTML, one file) is written to build/demo/report.html.
# Installs the packages, builds the host release, then runs the zenith CLI step by step.
set -euo pipefail
cd "$(dirname "$0")/.."
bash tools/setup.sh
cmake --preset host-release >/dev/null
cmake --build --preset host-release
zenith=build/host-release/bin/zenith
camera=tests/tools/data/truth_camera.json
out=build/demo
mkdir -p "$out"
site=(--lat 38.522222 --lon 121.394444 --height 50)
weather=(--pressure 1013 --temperature 5 --humidity 0.5)

echo "== on-board catalog"
"$zenith" catalog info

echo "== 1. four zenith frames, five minutes apart, from a level base (simulated)"
frames=()
for i in 0 1 2 3; do
  utc=$(date -u -d "2011-12-14 11:53:39 UTC + $((i * 5)) minutes" +%Y-%m-%dT%H:%M:%S.343Z)
  "$zenith" simulate -o "$out/zenith$i.fits" --utc "$utc" "${site[@]}" "${weather[@]}" \
    --camera "$camera" --seed $((i + 1)) --truth "$out/zenith$i.truth.json"
  frames+=("$out/zenith$i.fits")
done

echo "== 2. factory calibration (14-parameter model, all four frames)"
"$zenith" calibrate "${frames[@]}" "${weather[@]}" -o "$out/factory.zcal" --json \
  --report "$out/report.html" > "$out/factory.json"
python3 - "$out/factory.json" "$out/zenith0.truth.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
p = r["params"]
print(f"valid: {r['valid']}   frames: {r['frames']}   stars used: {r['stars_used']}   rejected: {r['stars_rejected']}")
print("params (seed's units, measured -> reference, centred px):")
print("  " + "  ".join(f"{k}={p[k]:.6g}" for k in ("a", "b", "c", "d", "e", "f")))
print("  " + "  ".join(f"{k}={p[k]:.4g}" for k in ("k14", "k15", "k16", "k17", "k24", "k25", "k26", "k27")))
print(f"theta1 {r['theta1_deg']:.4f} deg  theta2 {r['theta2_deg']:.4f} deg  m {r['m']:.6f}  n {r['n']:.6f}")
print(f"residual RMS: RA {r['residual_rms_arcsec']['ra']:.3f}\"  Dec {r['residual_rms_arcsec']['dec']:.3f}\"   "
      f"x {r['residual_rms_px']['x']:.3f} px  y {r['residual_rms_px']['y']:.3f} px")
t = json.load(open(sys.argv[2]))["camera"]
nominal_x, nominal_y = 160 / (6.4672 / 768), 160 / (4.8306 / 576)
print(f"simulator truth: camera turned {t['boresight_rotation_deg']} deg about its boresight "
      f"(theta), tilted {t['tilt_x_deg']}/{t['tilt_y_deg']} deg (c, f), focal length x{t['focal_length_x_px'] / nominal_x:.4f} "
      f"/ x{t['focal_length_y_px'] / nominal_y:.4f} (m, n = the inverse), radial k1 {t['k1']}")
PY

echo "== 3. attitude of the calibrated sensor on a base at heading 37, pitch 2, roll -1.5 deg"
tilted=()
for i in 0 1 2; do
  "$zenith" simulate -o "$out/tilted$i.fits" --utc "2011-12-14T12:30:0$i.000Z" "${site[@]}" \
    "${weather[@]}" --camera "$camera" --seed $((i + 100)) --base-attitude 37,2,-1.5
  tilted+=("$out/tilted$i.fits")
done
"$zenith" attitude "${tilted[@]}" "${weather[@]}" --calib "$out/factory.zcal" --prior-radius 4

echo "== done: frames, truth and results are in $out/"
echo "calibration report (open in a browser): $(cd "$out" && pwd)/report.html"

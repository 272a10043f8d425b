#!/usr/bin/python3
"""Zenith side by side with its peers on the same simulated frames, in one run (tools/compare.sh).

Per frame, alternating ours and the peer:
  centroiding     zenith_compare_runner centroids (find_centroids, C++, timed in-process)
                  vs SEP (sep.Background, sep.extract, sep.flux_radius, sep.winpos: the windowed
                  positions its documentation recommends; timed in-process in Python)
  identification  zenith_compare_runner identify (the frame pipeline from the prior, in-process;
                  and the same as one process per frame) vs astrometry.net solve-field with the
                  scale hint, with and without the position hint of the same prior
  calibration     zenith calibrate --json (6 and 14 parameters) vs astropy fit_wcs_from_points
                  (TAN, and TAN-SIP of degree 3) on the same stars, and vs the SIP fit of
                  solve-field --tweak-order 3 on its own matches (.corr)
Errors are against the simulator's truth: centroids against the true star positions, pointing
against the sky direction of the image centre and the direction of the +x axis there.
"""
import argparse
import json
import math
import os
import resource
import subprocess
import sys
import time

import numpy as np
import sep
from astropy.coordinates import SkyCoord
from astropy.io import fits
from astropy.wcs import WCS
from astropy.wcs.utils import fit_wcs_from_points
import astropy.units as u

SITE = ["--lat", "38.522222", "--lon", "121.394444", "--height", "50"]
WEATHER = ["--pressure", "1013", "--temperature", "5", "--humidity", "0.5"]
WIDTH, HEIGHT = 768, 576
CX, CY = (WIDTH - 1) / 2, (HEIGHT - 1) / 2  # centred px -> raw px offsets (frames.md)
ARCSEC = math.pi / 180 / 3600
# Centred pixels that describe a pointing: the image centre, then a 5 x 5 grid over the frame
# (the same list as pointing_grid_px() in compare_runner.cpp).
GRID_PX = [(0.0, 0.0)] + [(x, y) for y in (-240.0, -120.0, 0.0, 120.0, 240.0)
                          for x in (-300.0, -150.0, 0.0, 150.0, 300.0)]


def run_json(cmd, stdin=None):
    p = subprocess.run(cmd, input=stdin, capture_output=True, text=True)
    if p.returncode not in (0, 4):
        raise RuntimeError(f"{' '.join(cmd)}: exit {p.returncode}: {p.stderr.strip()}")
    return json.loads(p.stdout)


def unit(ra_deg, dec_deg):
    ra, dec = math.radians(ra_deg), math.radians(dec_deg)
    return np.array([math.cos(dec) * math.cos(ra), math.cos(dec) * math.sin(ra), math.sin(dec)])


def radec(v):
    v = v / np.linalg.norm(v)
    return [math.degrees(math.atan2(v[1], v[0])) % 360, math.degrees(math.asin(v[2]))]


# --- the frames ----------------------------------------------------------------------------

def frame_plan(n):
    """n frames through a night at the seed's site, every 40 min (different sky); even ones
    from a level base, odd ones from a tilted base (the prior is the base attitude)."""
    rng = np.random.default_rng(8)
    plan = []
    for i in range(n):
        minutes = 40 * i
        utc = f"2011-12-14T{10 + minutes // 60:02d}:{minutes % 60:02d}:{(17 * i) % 60:02d}.000Z"
        if i % 2 == 0:
            base = "0,0,0"
        else:
            base = f"{rng.uniform(0, 360):.3f},{rng.uniform(-3, 3):.3f},{rng.uniform(-3, 3):.3f}"
        plan.append({"index": i, "utc": utc, "base": base, "seed": 11 + i})
    return plan


def simulate(args, f, work):
    path = os.path.join(work, f"frame{f['index']:02d}.fits")
    truth = os.path.join(work, f"frame{f['index']:02d}.truth.json")
    subprocess.run([args.zenith, "simulate", "-o", path, "--utc", f["utc"], *SITE, *WEATHER,
                    "--camera", args.camera, "--seed", str(f["seed"]), "--base-attitude",
                    f["base"], "--truth", truth], check=True, capture_output=True)
    return path, json.load(open(truth))


def truth_pointing(args, frame, truth):
    """ICRS directions of the GRID_PX pixels from the true image positions and ned directions
    of the simulated stars (cubic fit in the tangent plane; its residual is reported),
    converted with our ERFA astrometry (icrs-from-ned)."""
    xy = np.array([[s["x_px"], s["y_px"]] for s in truth["stars"]])
    d = np.array([s["dir_ned"] for s in truth["stars"]])
    t = d.mean(axis=0)
    t /= np.linalg.norm(t)
    e1 = np.cross(t, [1.0, 0.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(t, e1)
    w = d @ t
    xi, eta = (d @ e1) / w, (d @ e2) / w
    def terms(x, y):
        x, y = np.asarray(x) / 400, np.asarray(y) / 400
        return np.stack([np.ones_like(x), x, y, x * x, x * y, y * y, x**3, x * x * y, x * y * y,
                         y**3], axis=-1)
    a = terms(xy[:, 0], xy[:, 1])
    cxi = np.linalg.lstsq(a, xi, rcond=None)[0]
    ceta = np.linalg.lstsq(a, eta, rcond=None)[0]
    fit_rms_arcsec = math.sqrt(np.mean((a @ cxi - xi) ** 2 + (a @ ceta - eta) ** 2)) / ARCSEC
    points = terms([g[0] for g in GRID_PX], [g[1] for g in GRID_PX])
    ned = [(t + p @ cxi * e1 + p @ ceta * e2) for p in points]
    ned = [list(v / np.linalg.norm(v)) for v in ned]
    icrs = run_json([args.runner, "icrs-from-ned", frame, *WEATHER], json.dumps(ned))
    return np.array([unit(*r) for r in icrs]), fit_rms_arcsec


def pointing_error(grid, true_grid):
    """Angle between the estimated and true image centres, and the rotation about the true
    centre of the rotation that best maps the true grid directions onto the estimated ones
    (Kabsch), arcsec."""
    c, tc = grid[0], true_grid[0]
    err = math.atan2(np.linalg.norm(np.cross(c, tc)), c @ tc)
    u_, _, vt = np.linalg.svd(grid.T @ true_grid)
    d = np.diag([1.0, 1.0, np.linalg.det(u_ @ vt)])
    r = u_ @ d @ vt  # estimated ~ r @ true
    angle = math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2)))
    axis = np.array([r[2, 1] - r[1, 2], r[0, 2] - r[2, 0], r[1, 0] - r[0, 1]])
    omega = axis / np.linalg.norm(axis) * angle if angle > 0 else np.zeros(3)
    return err / ARCSEC, float(omega @ tc) / ARCSEC


# --- centroiding ---------------------------------------------------------------------------

def sep_centroids(data, repeat):
    """SEP as its documentation recommends for the best positions: background map, extraction
    at 3 sigma of the global RMS (the default matched filter; this finds the stars ours finds,
    5 sigma misses a third of them), the half-light radius, then windowed positions with
    sig = 2/2.35 * r_half (Source Extractor's XWIN/YWIN)."""
    wall, cpu = [], []
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        bkg = sep.Background(data)
        sub = data - bkg
        objs = sep.extract(sub, 3.0, err=bkg.globalrms)
        r, _ = sep.flux_radius(sub, objs["x"], objs["y"], 6.0 * objs["a"], 0.5,
                               normflux=objs["flux"], subpix=5)
        xw, yw, _ = sep.winpos(sub, objs["x"], objs["y"], 2.0 / 2.35 * r)
        wall.append((time.perf_counter() - t0) * 1e6)
        cpu.append((time.process_time() - c0) * 1e6)
    return {"median_us": float(np.median(wall)), "median_cpu_us": float(np.median(cpu)),
            "windowed": np.stack([xw, yw], axis=1), "isophotal": np.stack([objs["x"], objs["y"]],
                                                                           axis=1)}


def match(truth_xy, found_xy, radius_px=1.0):
    """For each truth star, the index of the nearest found position within radius, or -1."""
    out = np.full(len(truth_xy), -1)
    if len(found_xy) == 0:
        return out
    for i, t in enumerate(truth_xy):
        d = np.hypot(found_xy[:, 0] - t[0], found_xy[:, 1] - t[1])
        j = int(np.argmin(d))
        if d[j] <= radius_px:
            out[i] = j
    return out


def compare_centroids(args, frame, truth):
    ours = run_json([args.runner, "centroids", frame, "--repeat", str(args.repeat)])
    data = fits.getdata(frame).astype(np.float32)  # native float32 for SEP (not timed)
    theirs = sep_centroids(data, args.repeat)
    truth_xy = np.array([[s["col_px"], s["row_px"]] for s in truth["stars"]])
    ours_xy = np.array([[s["col_px"], s["row_px"]] for s in ours["stars"]]).reshape(-1, 2)
    m_ours = match(truth_xy, ours_xy)
    m_win = match(truth_xy, theirs["windowed"])
    m_iso = match(truth_xy, theirs["isophotal"])
    common = (m_ours >= 0) & (m_win >= 0) & (m_iso >= 0)
    def sq(found, m):
        d = found[m[common]] - truth_xy[common]
        return list((d**2).sum(axis=1))
    return {
        "ours_us": ours["median_us"], "ours_cpu_us": ours["median_cpu_us"],
        "sep_us": theirs["median_us"], "sep_cpu_us": theirs["median_cpu_us"],
        "truth_stars": len(truth_xy), "ours_found": len(ours_xy),
        "sep_found": len(theirs["windowed"]), "ours_matched": int((m_ours >= 0).sum()),
        "sep_matched": int((m_win >= 0).sum()), "common": int(common.sum()),
        "ours_sq": sq(ours_xy, m_ours), "sep_win_sq": sq(theirs["windowed"], m_win),
        "sep_iso_sq": sq(theirs["isophotal"], m_iso),
    }


# --- identification ------------------------------------------------------------------------

def solve_field(frame, outdir, prior=None, cpulimit=60):
    os.makedirs(outdir, exist_ok=True)
    base = os.path.splitext(os.path.basename(frame))[0]
    cmd = ["solve-field", frame, "--dir", outdir, "--no-plots", "--overwrite", "--new-fits",
           "none", "--scale-units", "arcsecperpix", "--scale-low", "10", "--scale-high", "12",
           "--cpulimit", str(cpulimit), "--tweak-order", "3"]
    if prior is not None:
        cmd += ["--ra", f"{prior[0]:.6f}", "--dec", f"{prior[1]:.6f}", "--radius", "3"]
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    open(os.path.join(outdir, base + ".log"), "w").write(p.stdout + p.stderr)
    out = {"wall_s": wall, "cpu_s": cpu,
           "solved": os.path.exists(os.path.join(outdir, base + ".solved"))}
    if out["solved"]:
        w = WCS(fits.getheader(os.path.join(outdir, base + ".wcs")))
        sky = w.all_pix2world([[x + CX, y + CY] for x, y in GRID_PX], 0)
        out["grid"] = np.array([unit(*p) for p in sky])
        corr = fits.getdata(os.path.join(outdir, base + ".corr"))
        dx, dy = corr["field_x"] - corr["index_x"], corr["field_y"] - corr["index_y"]
        f_sky = SkyCoord(corr["field_ra"] * u.deg, corr["field_dec"] * u.deg)
        i_sky = SkyCoord(corr["index_ra"] * u.deg, corr["index_dec"] * u.deg)
        out["sip_sq_px"] = list(dx**2 + dy**2)
        out["sip_sq_arcsec"] = list(f_sky.separation(i_sky).arcsec ** 2)
    return out


def compare_identification(args, frame, f, truth, work, factory):
    true_grid, fit_rms = truth_pointing(args, frame, truth)
    base_args = [frame, "--catalog", args.catalog, "--base-attitude", f["base"], *WEATHER]
    ours = run_json([args.runner, "identify", *base_args, "--repeat", str(args.repeat_identify)])
    t0 = time.perf_counter()
    run_json([args.runner, "identify", *base_args, "--repeat", "1"])
    ours_process_s = time.perf_counter() - t0
    calibrated = run_json([args.runner, "identify", *base_args, "--repeat", "1", "--calib",
                           factory])
    r = {"truth_fit_rms_arcsec": fit_rms, "ours_us": ours["median_us"],
         "ours_cpu_us": ours["median_cpu_us"], "ours_process_s": ours_process_s,
         "ours_valid": ours["valid"], "ours_calibrated_valid": calibrated["valid"]}
    if ours["valid"]:
        r["ours_err"] = pointing_error(np.array([unit(*p) for p in ours["grid_icrs_deg"]]),
                                       true_grid)
    if calibrated["valid"]:
        r["ours_calibrated_err"] = pointing_error(
            np.array([unit(*p) for p in calibrated["grid_icrs_deg"]]), true_grid)
    for name, prior in (("sf_prior", ours["prior_icrs_deg"]), ("sf_blind", None)):
        s = solve_field(frame, os.path.join(work, name), prior, args.cpulimit)
        r[name] = {k: v for k, v in s.items() if k != "grid"}
        if s["solved"]:
            r[name]["err"] = pointing_error(s["grid"], true_grid)
    return r


def factory_calibration(args):
    """The calibration a factory would make (tools/demo.sh): four zenith frames from a level
    base, five minutes apart, 14 parameters; used for the calibrated pointing of ours."""
    frames = []
    for i, utc in enumerate(["2011-12-14T11:53:39.343Z", "2011-12-14T11:58:39.343Z",
                             "2011-12-14T12:03:39.343Z", "2011-12-14T12:08:39.343Z"]):
        path = os.path.join(args.work, f"factory{i}.fits")
        subprocess.run([args.zenith, "simulate", "-o", path, "--utc", utc, *SITE, *WEATHER,
                        "--camera", args.camera, "--seed", str(i + 1)],
                       check=True, capture_output=True)
        frames.append(path)
    out = os.path.join(args.work, "factory.zcal")
    subprocess.run([args.zenith, "calibrate", *frames, *WEATHER, "-o", out], check=True,
                   capture_output=True)
    return out


# --- calibration ---------------------------------------------------------------------------

def compare_calibration(args, frame, f):
    out = {}
    for model in (6, 14):
        cal = run_json([args.zenith, "calibrate", frame, *WEATHER, "--base-attitude", f["base"],
                        "--model", str(model), "--json"])
        if not cal.get("valid") or "stars" not in cal:
            out[model] = {"valid": False}
            continue
        stars = [s for s in cal["stars"] if not s["rejected"]]
        obs = SkyCoord([s["alpha_deg"] for s in stars] * u.deg,
                       [s["delta_deg"] for s in stars] * u.deg)
        calibrated = SkyCoord([s["alpha_b_deg"] for s in stars] * u.deg,
                              [s["delta_b_deg"] for s in stars] * u.deg)
        xy = np.array([[s["x_px"] + CX, s["y_px"] + CY] for s in stars])
        ours_sq_arcsec = list(calibrated.separation(obs).arcsec ** 2)
        rms = cal["residual_rms_px"]
        w = fit_wcs_from_points((xy[:, 0], xy[:, 1]), obs, projection="TAN",
                                sip_degree=3 if model == 14 else None)
        px = np.array(w.world_to_pixel(obs)).T
        back = w.pixel_to_world(xy[:, 0], xy[:, 1])
        out[model] = {
            "valid": True, "stars": len(stars),
            "ours_sq_px_sum": (rms["x"] ** 2 + rms["y"] ** 2) * len(stars),
            "ours_sq_arcsec": ours_sq_arcsec,
            "astropy_sq_px": list(((px - xy) ** 2).sum(axis=1)),
            "astropy_sq_arcsec": list(back.separation(obs).arcsec ** 2),
        }
    return out


# --- the table -----------------------------------------------------------------------------

def rms(values):
    return math.sqrt(sum(values) / len(values)) if values else float("nan")


def ratio(a, b):
    return a / b if b else float("nan")


def pointing_stats(errs):
    if not errs:
        return "—"
    c = np.array([e[0] for e in errs])
    roll = np.array([abs(e[1]) for e in errs])
    return (f'{np.median(c):.2f}" / {c.max():.2f}" ; roll {np.median(roll):.2f}" / '
            f'{roll.max():.2f}"')


def table(results, machine, args):
    cen = [r["centroid"] for r in results]
    ide = [r["identify"] for r in results]
    cal = [r["calib"] for r in results]
    n = len(results)
    lines = []
    add = lines.append
    ours_t = float(np.median([c["ours_us"] for c in cen]))
    sep_t = float(np.median([c["sep_us"] for c in cen]))
    ours_c = float(np.median([c["ours_cpu_us"] for c in cen]))
    sep_c = float(np.median([c["sep_cpu_us"] for c in cen]))
    e_ours = rms(sum((c["ours_sq"] for c in cen), []))
    e_win = rms(sum((c["sep_win_sq"] for c in cen), []))
    e_iso = rms(sum((c["sep_iso_sq"] for c in cen), []))
    common = sum(c["common"] for c in cen)
    add(f"Side by side on {n} simulated 768 x 576 16-bit frames (tools/compare.sh), ours and the "
        "peer alternately frame by frame in one run.")
    add("")
    add("| measure | ours | theirs | ours / theirs |")
    add("|---|---:|---:|---:|")
    add(f"| **centroiding** vs SEP {sep.__version__}: time per frame, wall (median) | "
        f"{ours_t:.0f} µs | {sep_t:.0f} µs | {ratio(ours_t, sep_t):.3f} ({ratio(sep_t, ours_t):.1f}× faster) |")
    add(f"| centroiding: CPU time per frame (median) | {ours_c:.0f} µs | {sep_c:.0f} µs | "
        f"{ratio(ours_c, sep_c):.3f} |")
    add(f"| centroid RMS error vs truth, same {common} stars (SEP windowed) | {e_ours:.4f} px | "
        f"{e_win:.4f} px | {ratio(e_ours, e_win):.3f} |")
    add(f"| centroid RMS error vs truth, same stars (SEP isophotal barycentre) | {e_ours:.4f} px | "
        f"{e_iso:.4f} px | {ratio(e_ours, e_iso):.3f} |")
    add(f"| stars found / matched to truth within 1 px (of {sum(c['truth_stars'] for c in cen)} "
        f"in the fields) | {sum(c['ours_found'] for c in cen)} / "
        f"{sum(c['ours_matched'] for c in cen)} | {sum(c['sep_found'] for c in cen)} / "
        f"{sum(c['sep_matched'] for c in cen)} | |")
    ok = [i for i in ide if i["ours_valid"]]
    ours_w = float(np.median([i["ours_us"] for i in ide])) * 1e-6
    ours_cpu = float(np.median([i["ours_cpu_us"] for i in ide])) * 1e-6
    ours_p = float(np.median([i["ours_process_s"] for i in ide]))
    for name, label in (("sf_prior", "with the position hint (the prior, 3°)"),
                        ("sf_blind", "blind (scale hint only)")):
        solved = [i for i in ide if i[name]["solved"]]
        sf_wall = float(np.median([i[name]["wall_s"] for i in ide]))
        sf_cpu = float(np.median([i[name]["cpu_s"] for i in ide]))
        add(f"| **identification** (ours from the prior) vs solve-field {label}: success | "
            f"{len(ok)}/{n} | {len(solved)}/{n} | |")
        add(f"| … time per frame, wall (median; ours in-process) | {ours_w * 1e3:.2f} ms | "
            f"{sf_wall:.2f} s | {ratio(ours_w, sf_wall):.2e} ({ratio(sf_wall, ours_w):.0f}× faster) |")
        add(f"| … CPU time per frame (median) | {ours_cpu * 1e3:.2f} ms | {sf_cpu:.2f} s | "
            f"{ratio(ours_cpu, sf_cpu):.2e} ({ratio(sf_cpu, ours_cpu):.0f}× faster) |")
        add(f"| … wall per frame as one process each (ours: start, catalog read, one frame) | "
            f"{ours_p * 1e3:.0f} ms | {sf_wall:.2f} s | {ratio(ours_p, sf_wall):.3f} "
            f"({ratio(sf_wall, ours_p):.0f}× faster) |")
    sf = {name: pointing_stats([i[name]["err"] for i in ide if i[name]["solved"]])
          for name in ("sf_prior", "sf_blind")}
    add(f"| **pointing error** vs truth, image centre median / max; roll median / max: ours "
        f"uncalibrated vs solve-field with the hint | {pointing_stats([i['ours_err'] for i in ok])} "
        f"| {sf['sf_prior']} | |")
    cal_ok = [i for i in ide if i["ours_calibrated_valid"]]
    add(f"| … ours with the factory calibration ({len(cal_ok)}/{n} valid) vs solve-field blind | "
        f"{pointing_stats([i['ours_calibrated_err'] for i in cal_ok])} | {sf['sf_blind']} | |")
    def ours_calibration(model):
        good = [c[model] for c in cal if c[model]["valid"]]
        stars = sum(g["stars"] for g in good)
        px = math.sqrt(sum(g["ours_sq_px_sum"] for g in good) / stars) if stars else float("nan")
        return good, stars, px, rms(sum((g["ours_sq_arcsec"] for g in good), []))
    def residual_row(label, ours_px, ours_as, px, arcsec):
        add(f"| {label} | {ours_px:.4f} px / {ours_as:.3f}\" | {px:.4f} px / {arcsec:.3f}\" | "
            f"{ratio(ours_px, px):.3f} / {ratio(ours_as, arcsec):.3f} |")
    for model, peer in ((6, "astropy fit_wcs_from_points TAN (6 parameters)"),
                        (14, "astropy fit_wcs_from_points TAN-SIP degree 3 (20 parameters)")):
        good, stars, ours_px, ours_as = ours_calibration(model)
        residual_row(f"**calibration** {model} parameters vs {peer}: residual RMS, same {stars} "
                     f"stars of {len(good)} single-frame solutions", ours_px, ours_as,
                     rms(sum((g["astropy_sq_px"] for g in good), [])),
                     rms(sum((g["astropy_sq_arcsec"] for g in good), [])))
    sip = [i["sf_prior"] for i in ide if i["sf_prior"]["solved"]]
    if sip:
        _, _, ours_px, ours_as = ours_calibration(14)
        residual_row(f"calibration 14 parameters vs astrometry.net SIP (--tweak-order 3) on its "
                     f"own {sum(len(s['sip_sq_px']) for s in sip)} matches of {len(sip)} frames: "
                     "residual RMS", ours_px, ours_as, rms(sum((s["sip_sq_px"] for s in sip), [])),
                     rms(sum((s["sip_sq_arcsec"] for s in sip), [])))
    fit = max(i["truth_fit_rms_arcsec"] for i in ide)
    add("")
    add("Notes. Timings: ours is timed in C++ (steady clock and thread CPU time around each call), "
        f"SEP in Python (perf_counter and process_time around the SEP calls only; the frame is "
        f"converted to float32 beforehand, untimed), medians of {args.repeat} calls per frame, then "
        "the median over frames. Our identification time is the whole frame pipeline from the prior "
        "(centroids, observed places of the catalog cone, identification, attitude); solve-field "
        "is timed as the command (its own source extraction, index loading and process start-up "
        "included), CPU = user + system of its child processes. Pointing truth: the true image "
        "positions and directions of the simulated stars, fitted by a cubic in the tangent plane "
        f"(residual at most {fit:.4f}\"), converted to ICRS with our ERFA astrometry; roll is the "
        "rotation about the centre of the best rotation between the true and estimated directions "
        "of a 5 x 5 pixel grid. Ours uncalibrated: the frame pipeline's attitude with the nominal "
        "focal length and the identity model; with the factory calibration: the 14-parameter "
        "calibration from four other zenith frames (as tools/demo.sh), as the sensor runs. "
        "Calibration: the sky positions are the stars' observed places as apparent RA/Dec of date "
        "(what our solver fits); astropy's fit_wcs_from_points fits CRPIX and the CD matrix (+ SIP) "
        "about the stars' mean direction; ours is the 6/14-parameter zenith model from one frame; "
        "astrometry.net's SIP residual is on its own Tycho-2 matches (field vs index positions in "
        "its .corr file), not the same stars.")
    add("")
    for line in machine:
        add(f"- {line}")
    add(f"- load average at the end: {' '.join(open('/proc/loadavg').read().split()[:3])}")
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--zenith", required=True)
    ap.add_argument("--runner", required=True)
    ap.add_argument("--catalog", required=True)
    ap.add_argument("--camera", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--machine", required=True)
    ap.add_argument("--frames", type=int, default=12)
    ap.add_argument("--repeat", type=int, default=50)
    ap.add_argument("--repeat-identify", type=int, default=20)
    ap.add_argument("--cpulimit", type=int, default=60)
    args = ap.parse_args()
    os.makedirs(args.work, exist_ok=True)
    os.makedirs(args.out, exist_ok=True)
    factory = factory_calibration(args)
    results = []
    for f in frame_plan(args.frames):
        frame, truth = simulate(args, f, args.work)
        r = {"frame": frame, "utc": f["utc"], "base": f["base"]}
        r["centroid"] = compare_centroids(args, frame, truth)
        r["identify"] = compare_identification(args, frame, f, truth, args.work, factory)
        r["calib"] = compare_calibration(args, frame, f)
        c, i = r["centroid"], r["identify"]
        print(f"{os.path.basename(frame)} {f['utc']} base {f['base']}: centroids ours "
              f"{c['ours_us']:.0f} us, SEP {c['sep_us']:.0f} us; identify ours "
              f"{'ok' if i['ours_valid'] else 'FAILED'} {i['ours_us'] / 1e3:.2f} ms, solve-field "
              f"prior {'ok' if i['sf_prior']['solved'] else 'FAILED'} {i['sf_prior']['wall_s']:.1f} s, "
              f"blind {'ok' if i['sf_blind']['solved'] else 'FAILED'} {i['sf_blind']['wall_s']:.1f} s",
              file=sys.stderr, flush=True)
        results.append(r)
    machine = open(args.machine).read().strip().splitlines()
    json.dump(results, open(os.path.join(args.out, "results.json"), "w"), indent=1,
              default=lambda o: o.tolist() if hasattr(o, "tolist") else str(o))
    text = table(results, machine, args)
    open(os.path.join(args.out, "table.md"), "w").write(text + "\n")
    print(text)


if __name__ == "__main__":
    main()

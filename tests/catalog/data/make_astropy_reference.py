#!/usr/bin/python3
"""Independent reference for the observed and apparent places of tests/catalog.

Run with Debian's interpreter (python3-astropy, python3-erfa):
    /usr/bin/python3 tests/catalog/data/make_astropy_reference.py > tests/catalog/data/astropy_reference.csv

For several sites (both hemispheres, high latitudes), times (2011 to 2030) and weather (with
and without refraction), stars are placed at chosen zenith distances and azimuths (their ICRS
J2000 places are found once through astropy's own inverse), given proper motion and parallax,
moved to the frame's date with SkyCoord.apply_space_motion and transformed with astropy to
AltAz (observed) and TETE (apparent place, true equator and equinox of date). No IERS table
is downloaded: dUT1 is set on the Time, and the polar motion astropy takes from its bundled
table is written into the file so the test uses the same value.
"""
import csv
import sys
import warnings

import astropy.units as u
from astropy.coordinates import AltAz, EarthLocation, SkyCoord, TETE
from astropy.coordinates.builtin_frames.utils import get_polar_motion
from astropy.time import Time
from astropy.utils import iers

iers.conf.auto_download = False
warnings.simplefilter("ignore")

SITES = [  # latitude deg, east longitude deg, height m
    (38.522222, 121.394444, 50.0),  # the seed's site
    (-33.9249, 18.4241, 10.0),
    (78.2232, 15.6267, 400.0),
    (-77.846, 166.676, 20.0),
]
TIMES = [  # UTC, dUT1 s
    ("2011-12-14T11:53:39.343", -0.3),
    ("2019-06-21T03:00:00.000", -0.2),
    ("2024-03-01T22:15:30.500", 0.0),
    ("2030-09-15T18:00:00.000", 0.1),
]
WEATHER = [(0.0, 15.0, 0.0, 0.55), (1013.25, 10.0, 0.5, 0.55)]  # hPa, C, rh, um
PLACES = [(0.5, 30.0), (5.0, 100.0), (20.0, 200.0), (45.0, 300.0), (70.0, 45.0)]  # zd, az deg
MOTIONS = [(0.0, 0.0, 0.0), (-546.01, -1223.07, 379.21), (200.94, 286.23, 130.23),
           (-798.58, 10328.12, 548.31), (12.5, -7.25, 3.0)]  # mas/yr, mas/yr, mas

writer = csv.writer(sys.stdout, lineterminator="\n")
writer.writerow(["utc", "lat_deg", "lon_deg", "height_m", "dut1_s", "xp_arcsec", "yp_arcsec",
                 "pressure_hpa", "temperature_c", "humidity", "wavelength_um", "ra_deg",
                 "dec_deg", "pm_ra_cosdec_mas_yr", "pm_dec_mas_yr", "parallax_mas", "az_deg",
                 "el_deg", "ra_app_deg", "dec_app_deg", "gast_deg"])
for lat, lon, height in SITES:
    location = EarthLocation.from_geodetic(lon * u.deg, lat * u.deg, height * u.m)
    for iso, dut1 in TIMES:
        t = Time(iso, scale="utc")
        t.delta_ut1_utc = dut1
        xp_rad, yp_rad = get_polar_motion(t)  # radians
        xp, yp = (float(xp_rad) * u.rad).to(u.arcsec), (float(yp_rad) * u.rad).to(u.arcsec)
        gast = t.sidereal_time("apparent", "greenwich", model="IAU2006A").to_value(u.deg)
        for pressure, temperature, humidity, wavelength in WEATHER:
            frame = AltAz(obstime=t, location=location, pressure=pressure * u.hPa,
                          temperature=temperature * u.deg_C, relative_humidity=humidity,
                          obswl=wavelength * u.micron)
            for k, (zd, az) in enumerate(PLACES):
                pm_ra, pm_dec, parallax = MOTIONS[k % len(MOTIONS)]
                icrs_now = SkyCoord(az=az * u.deg, alt=(90.0 - zd) * u.deg, frame=frame).icrs
                star = SkyCoord(ra=icrs_now.ra, dec=icrs_now.dec,
                                pm_ra_cosdec=pm_ra * u.mas / u.yr, pm_dec=pm_dec * u.mas / u.yr,
                                distance=(1000.0 / parallax if parallax else 1e9) * u.pc,
                                radial_velocity=0 * u.km / u.s, obstime=Time("J2000", scale="tt"),
                                frame="icrs")
                if pm_ra or pm_dec or parallax:
                    moved = star.apply_space_motion(new_obstime=t)
                else:
                    moved = SkyCoord(ra=star.ra, dec=star.dec, frame="icrs")
                observed = moved.transform_to(frame)
                apparent = moved.transform_to(TETE(obstime=t))
                writer.writerow([iso + "Z", lat, lon, height, dut1,
                                 f"{xp.to_value(u.arcsec):.9f}", f"{yp.to_value(u.arcsec):.9f}",
                                 pressure, temperature, humidity, wavelength,
                                 f"{star.ra.deg:.12f}", f"{star.dec.deg:.12f}", pm_ra, pm_dec,
                                 parallax, f"{observed.az.deg:.12f}", f"{observed.alt.deg:.12f}",
                                 f"{apparent.ra.deg:.12f}", f"{apparent.dec.deg:.12f}",
                                 f"{gast:.12f}"])

#!/usr/bin/python3
"""Independent reference for the seed's zenith of date (tests/catalog/astrometry_test.cpp,
tests/calib/seed_example_test.cpp), printed as the C++ constants those tests hold.

Run with Debian's interpreter (python3-astropy, python3-erfa):
    /usr/bin/python3 tests/catalog/data/make_zenith_reference.py

The seed's site (38 deg 31' 20" N, 121 deg 23' 40" E) and time (2011-12-14T11:53:39.343 UTC).
The zenith of date (true equator and equinox of date, polar motion and deflection of the
vertical ignored) is RA = local apparent sidereal time (astropy's Time.sidereal_time, IAU
2006/2000A), Dec = geodetic latitude; with UT1 = UTC (the seed example) and with the IERS
UT1 - UTC of that day (-0.3976 s). The zenith's ICRS place (observed az 0, zenith distance 0,
no refraction, no polar motion) is ERFA's eraAtoc13 called from Python. No IERS table is
downloaded: dUT1 is set on the Time and passed to ERFA.
"""
import warnings

import astropy
import astropy.units as u
import erfa
import numpy as np
from astropy.time import Time
from astropy.utils import iers

iers.conf.auto_download = False
warnings.simplefilter("ignore")

LAT_DEG = 38.0 + 31.0 / 60 + 20.0 / 3600
LON_DEG = 121.0 + 23.0 / 60 + 40.0 / 3600
UTC = "2011-12-14T11:53:39.343"

print(f"// Made by tests/catalog/data/make_zenith_reference.py (astropy {astropy.__version__}, "
      f"pyerfa {erfa.__version__}).")
for name, dut1 in (("Utc", 0.0), ("Ut1", -0.3976)):
    t = Time(UTC, scale="utc")
    t.delta_ut1_utc = dut1
    last = t.sidereal_time("apparent", longitude=LON_DEG * u.deg, model="IAU2006A")
    gast = t.sidereal_time("apparent", "greenwich", model="IAU2006A")
    print(f"// dUT1 = {dut1} s")
    print(f"constexpr double kAstropyGast{name}Deg = {gast.to_value(u.deg):.12f};")
    print(f"constexpr double kAstropyZenithRa{name}Deg = {last.to_value(u.deg):.12f};  // LAST")
    ra, dec = erfa.atoc13("A", 0.0, 0.0, t.utc.jd1, t.utc.jd2, dut1, np.radians(LON_DEG),
                          np.radians(LAT_DEG), 0.0, 0.0, 0.0, 0.0, 15.0, 0.0, 0.55)
    print(f"constexpr double kErfaZenithIcrsRa{name}Deg = {np.degrees(ra):.12f};")
    print(f"constexpr double kErfaZenithIcrsDec{name}Deg = {np.degrees(dec):.12f};")
print(f"constexpr double kZenithDecDeg = {LAT_DEG:.12f};  // the geodetic latitude")

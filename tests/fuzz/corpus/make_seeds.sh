#!/usr/bin/env bash
# Writes the seed corpora of the frame-file, catalog and store fuzzers (the others' seeds are
# hand-written sentences and small flash images). Usage: make_seeds.sh BUILDER, with BUILDER
# a built zenith_catalog_builder (e.g. build/host-debug/tools/catalog_builder/...); needs
# Debian's python3-astropy for the FITS seeds.
set -euo pipefail
cd "$(dirname "$0")"
builder=$1
mkdir -p pgm_fuzzer fits_fuzzer catalog_fuzzer store_fuzzer

# PGM: 8-bit, 16-bit with a comment, and maxval 1.
printf 'P5\n4 3\n255\n\x00\x10\x20\x30\x40\x50\x60\x70\x80\x90\xa0\xff' >pgm_fuzzer/mono8.pgm
printf 'P5\n# 12-bit camera\n3 2\n4095\n\x00\x01\x0f\xff\x01\x00\x00\x00\x08\x00\x0a\xbc' \
  >pgm_fuzzer/mono16.pgm
printf 'P5 2 2 1\n\x00\x01\x01\x00' >pgm_fuzzer/binary.pgm

# FITS: 8-bit with DATE-OBS + EXPTIME and a sexagesimal site; unsigned 16-bit (BZERO 32768)
# with DATE-AVG and a numeric site.
/usr/bin/python3 - <<'PY'
import numpy as np
from astropy.io import fits

h = fits.PrimaryHDU(np.arange(12, dtype=np.uint8).reshape(3, 4))
h.header["EXPTIME"] = 0.25
h.header["TIMESYS"] = "UTC"
h.header["DATE-OBS"] = "2011-12-14T11:53:39.218"
h.header["SITELAT"] = "+39:54:26.4"
h.header["SITELONG"] = "116 23 29"
h.writeto("fits_fuzzer/mono8.fits", overwrite=True)

h = fits.PrimaryHDU((np.arange(20, dtype=np.uint16) * 3000).reshape(4, 5))
h.header["EXPTIME"] = 0.1
h.header["DATE-AVG"] = "2011-12-14T11:53:39.343"
h.header["SITELAT"] = 39.9
h.header["SITELONG"] = 116.4
h.header["SITEELEV"] = 50.0
h.writeto("fits_fuzzer/mono16.fits", overwrite=True)
PY

# Store: flash images of six 280-byte blocks (the fuzzer spreads its input over the six slots),
# each slot holding a store header, a 256-byte calibration record and the store's CRC: the
# version-1 record of tests/data alone in factory A, and with a version-2 record (the same
# calibration with its per-axis RMS) newer in self A.
/usr/bin/python3 - ../../data/calibration_record_v1.zcal <<'PY'
import struct, sys

def crc32c(data):
    crc = 0xFFFFFFFF
    for b in data:
        crc ^= b
        for _ in range(8):
            crc = (crc >> 1) ^ (0x82F63B78 if crc & 1 else 0)
    return crc ^ 0xFFFFFFFF

def slot(region, sequence, payload):
    header = struct.pack("<IHBBIII", 0x4C41435A, 1, region, region, len(payload), sequence, sequence)
    return header + payload + struct.pack("<I", crc32c(header + payload))

erased = b"\xff" * 280
v1 = open(sys.argv[1], "rb").read()
v2 = bytearray(v1)
v2[4:6] = struct.pack("<H", 2)
v2[184:216] = struct.pack("<4d", 0.78, 0.67, 0.071, 0.061)
v2[252:256] = struct.pack("<I", crc32c(bytes(v2[:252])))
v2 = bytes(v2)
open("store_fuzzer/record_v1_factory.bin", "wb").write(slot(1, 1, v1) + erased * 5)
open("store_fuzzer/record_v1_factory_v2_self.bin", "wb").write(
    slot(1, 1, v1) + erased + slot(2, 2, v2) + erased * 3)
PY

# Catalogs: the brightest stars of the real catalog on 1, 2 and 6 declination bands.
"$builder" --mag-limit 0.5 --bands 1 -o catalog_fuzzer/v0.5_1band.zcat
"$builder" --mag-limit 1.5 --bands 2 -o catalog_fuzzer/v1.5_2bands.zcat
"$builder" --mag-limit 2.5 --bands 6 -o catalog_fuzzer/v2.5_6bands.zcat

"""The astropy oracle of the FITS files snwfc writes.

    python fits_oracle.py DIR [DIR ...]

For every `*.fits` in each folder: `astropy.io.fits.open(checksum=True)` (CHECKSUM and
DATASUM verified), `verify("exception")` (the standard's rules), `astropy.wcs.WCS` of the
primary WCS and of every alternate one (`WCSNAMEa`), the optical axis's world coordinate
(CRPIX maps to 0; a wavelength cube's third axis is `CTYPE3 = 'WAVE'` in metres), and the `.npy` beside it equal to the FITS data (dtype float64, same
shape, bit for bit). Every `*.npy` without a FITS twin is a complex field: dtype
complex128, 2-d, and where a `<image>.fits` matches its name `<image>_field.npy`, `|E|^2`
equals that FITS intensity to 1e-12 relative. Any warning is an error. Exit code 0 when every
file passes.
"""

import pathlib
import sys
import warnings

import numpy as np
from astropy.io import fits
from astropy.wcs import WCS


def check(path: pathlib.Path) -> None:
    with fits.open(path, checksum=True) as hdul:
        hdul.verify("exception")
        assert len(hdul) == 1, f"{path}: {len(hdul)} HDUs"
        hdu = hdul[0]
        header = hdu.header
        for key in ("CHECKSUM", "DATASUM", "DATE", "CREATOR", "CONFHASH", "BUNIT", "BNORM"):
            assert key in header, f"{path}: no {key}"
        data = hdu.data
        keys = [""] + [k[-1] for k in header if k.startswith("WCSNAME") and len(k) == 8]
        for key in keys:
            wcs = WCS(header, key=key or " ")
            cube = header["NAXIS"] == 3
            assert wcs.naxis == (3 if cube else 2), f"{path}: WCS {key!r} has {wcs.naxis} axes"
            crpix = [header[f"CRPIX{i}{key}"] for i in (1, 2)]
            if cube:
                # A wavelength cube: the spectral axis is CTYPE3 = 'WAVE' in metres, plane k at
                # CRVAL3 + (k - 1) CDELT3.
                assert header[f"CTYPE3{key}"] == "WAVE" and header[f"CUNIT3{key}"] == "m", path
                world = wcs.wcs_pix2world([crpix + [1.0]], 1)[0]
                assert np.isclose(world[2], header[f"CRVAL3{key}"], rtol=1e-12), path
                world = world[:2]
            else:
                world = wcs.wcs_pix2world([crpix], 1)[0]
            assert np.allclose(world, 0.0, atol=1e-12), f"{path}: {key!r} axis at {world}"
        npy = np.load(path.with_suffix(".npy"))
        assert npy.dtype == np.float64, f"{path}: .npy dtype {npy.dtype}"
        assert npy.shape == data.shape, f"{path}: .npy {npy.shape} vs FITS {data.shape}"
        assert np.array_equal(npy.view(np.uint64), data.astype(np.float64).view(np.uint64)), (
            f"{path}: .npy differs from the FITS data"
        )


def check_complex(path: pathlib.Path) -> None:
    field = np.load(path)
    assert field.dtype == np.complex128, f"{path}: dtype {field.dtype}"
    assert field.ndim == 2, f"{path}: shape {field.shape}"
    if path.stem.endswith("_field"):
        image = path.with_name(path.stem[: -len("_field")] + ".fits")
        intensity = fits.getdata(image).astype(np.float64)
        assert field.shape == intensity.shape, f"{path}: {field.shape} vs {intensity.shape}"
        assert np.allclose(np.abs(field) ** 2, intensity, rtol=1e-12, atol=0.0), (
            f"{path}: |E|^2 differs from {image.name}"
        )


def main() -> int:
    warnings.simplefilter("error")
    folders = [pathlib.Path(a) for a in sys.argv[1:]]
    if not folders:
        print(__doc__)
        return 2
    n = m = 0
    for folder in folders:
        files = sorted(folder.glob("*.fits"))
        assert files, f"no FITS file in {folder}"
        for path in files:
            check(path)
            n += 1
        for path in sorted(folder.glob("*.npy")):
            if not path.with_suffix(".fits").exists():
                check_complex(path)
                m += 1
    print(
        f"fits_oracle: {n} FITS file(s) pass astropy's checksum, verify and WCS; "
        f"{m} complex128 field(s) load in numpy"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())

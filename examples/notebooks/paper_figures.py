"""The paper's Fig. 2 (speckle nulling on the Airy ring and the dark ring: before / after)
and the section 3 before / after of super-Nyquist wavefront control with the SCC, from
Python with matplotlib (the same code as paper_figures.ipynb).

    python examples/notebooks/paper_figures.py                 # the paper's sizes
    python examples/notebooks/paper_figures.py --small --out /tmp/figs   # CI: small sizes

Needs the package (`pip install ./python`) and matplotlib.
"""
import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm  # noqa: E402

import snwfc  # noqa: E402

HERE = pathlib.Path(__file__).resolve().parent
CONFIGS = HERE.parents[1] / "configs"


def extent(image, beam_ratio):
    """The image's extent in lambda/D (the axis at index n // 2)."""
    n = image.shape[0]
    lo, hi = -(n // 2) / beam_ratio, (n - 1 - n // 2) / beam_ratio
    return (lo, hi, lo, hi)


def fig2(small, progress):
    """Fig. 2: rows Airy ring / dark ring, columns spot + speckle / + anti-speckle."""
    overrides = {"image_size": 256, "supersampling": 4} if small else None
    fig, axes = plt.subplots(2, 2, figsize=(9, 8), constrained_layout=True)
    for row, case in zip(axes, ["airy-ring", "dark-ring"]):
        r = snwfc.null(CONFIGS / f"{case}.toml", overrides, progress=progress)
        s = r.summary
        q, (px, py) = s["beam_ratio"], s["point_of_interest_lambda_d"]
        for ax, key, title in zip(row, ["before", "after"], ["spot + speckle", "+ anti-speckle"]):
            img = np.clip(r.images[key], 1e-8, 1)
            im = ax.imshow(img, origin="lower", norm=LogNorm(1e-8, 1), cmap="magma",
                           extent=extent(img, q))
            ax.add_patch(plt.Circle((px, py), 0.5, fill=False, color="cyan"))
            half = 1.3 * max(abs(px), abs(py), 4)
            ax.set(xlim=(-half, half), ylim=(-half, half), xlabel="x (lambda/D)",
                   ylabel="y (lambda/D)", title=f"{case}: {title}")
        row[1].text(0.02, 0.02, f"contrast {s['final_contrast']['pixel']:.2e}",
                    transform=row[1].transAxes, color="w")
        fig.colorbar(im, ax=row, label="contrast")
    return fig


def section3(small, progress, out):
    """Section 3: the dark hole before / after the SCC loop (contrast, one colour scale)."""
    config = CONFIGS / ("scc-small.toml" if small else "scc-gpi.toml")
    r = snwfc.scc(config, progress=progress, out=out / "scc")
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6), constrained_layout=True)
    q = r.summary.get("beam_ratio", 4.0)
    for ax, key in zip(axes, ["before", "after"]):
        img = np.clip(r.images[key], 1e-10, 1)
        im = ax.imshow(img, origin="lower", norm=LogNorm(1e-9, 1e-3), cmap="inferno",
                       extent=extent(img, q))
        ax.set(title=f"SCC {key}", xlabel="x (lambda/D)", ylabel="y (lambda/D)")
    fig.colorbar(im, ax=axes, label="contrast")
    fig.suptitle(r.message.split(";")[0])
    return fig, r


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--small", action="store_true", help="small sizes (CI)")
    ap.add_argument("--out", type=pathlib.Path, default=pathlib.Path("out/notebooks"))
    ap.add_argument("--progress", action="store_true", help="progress bars")
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    fig2(a.small, a.progress or None).savefig(a.out / "fig2.png", dpi=90)
    fig, r = section3(a.small, a.progress or None, a.out)
    fig.savefig(a.out / "section3.png", dpi=90)
    print(f"fig2.png, section3.png in {a.out}; {r.message}")


if __name__ == "__main__":
    main()

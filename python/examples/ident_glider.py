"""Fit a Slocum's flight model from Python, as `sepiida ident glider` does, then again from a
pandas DataFrame of the same samples with a richer model.

    python3 python/examples/ident_glider.py "$SEPIIDA_GLIDER_DATA"/slocum/sebastian-2014-204-05-000.dbd

1. gliderflight's workflow on the dive (steady model, Cd0 and mass free against a 60-litre
   volume, 10–30 m), fitted on the first half and scored on the second;
2. the samples as a DataFrame, as a pilot would hold their own data, and the dynamic model
   (added mass) with the hull compressibility free too, on the same split.

Prints each fit's parameters (value ± σ), the constraint verdict and the RMS residual of
the vertical velocity on the fitted and the held-out samples.
"""

from __future__ import annotations

import argparse

import sepiida

REFERENCE = dict(
    depth=(10, 30),
    free=["cd0", "mass"],
    fix={"ah": 3.8, "cd1": 10.5, "volume": 60 / 1024},
    split=0.5,
)


def show(title: str, fit: sepiida.GliderFit) -> None:
    print(f"{title}: {fit.model} model, {fit.n_fitted} fitted samples")
    for p in fit.parameters.values():
        if p.free:
            print(f"  {p.name:<16} {p.value:12.6g} ± {p.std_error:.2g} {p.unit}")
    print(f"  verdict: {fit.verdict} (condition number {fit.condition_number:.3g}, "
          f"largest |correlation| {fit.max_abs_correlation:.3f})")
    print(f"  RMS w residual: fitted {fit.rms_fitted_m_s * 100:.4f} cm/s, held out "
          f"{fit.rms_held_out_m_s * 100:.4f} cm/s ({fit.n_held_out} samples)")


def main(argv: list[str] | None = None) -> tuple[sepiida.GliderFit, sepiida.GliderFit]:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("dive", help="a Slocum .dbd file (its .ebd beside it)")
    args = parser.parse_args(argv)

    steady = sepiida.ident_glider(args.dive, **REFERENCE)
    show("from the files", steady)

    # The same samples as one DataFrame per series (the files were cut at long gaps).
    frame = steady.to_pandas()
    dives = [frame[frame["series"] == k] for k in range(len(steady.series_names))]
    dynamic = sepiida.ident_glider(
        dives,
        family="slocum",
        model="dynamic",
        added_mass=(0.2, 0.98),
        **dict(REFERENCE, free=["cd0", "mass", "compress"]),
    )
    show("from a DataFrame", dynamic)
    return steady, dynamic


if __name__ == "__main__":
    main()

"""Command line: steady continuum prediction written to NetCDF.

    python -m analysis.continuum --theta 25 --mass-ratio 3 --heavy-fraction 0.5 \
        --height 25 [--b 0.041 --c 3] [--n-points 1001] --out prediction.nc
"""

from __future__ import annotations

import argparse
import sys

from analysis.continuum import predict
from analysis.continuum._predict import PAPER_B, PAPER_C
from analysis.core.netcdf import write_netcdf_atomic


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m analysis.continuum",
        description="Steady flow and segregation profiles of Tripathi & Khakhar (2013), "
        "§3.3/§4.3, written to NetCDF.",
    )
    p.add_argument("--theta", type=float, required=True, help="inclination in degrees")
    p.add_argument("--mass-ratio", type=float, required=True, help="m_H/m_L")
    p.add_argument("--heavy-fraction", type=float, required=True, help="total heavy fraction f_T")
    p.add_argument("--height", type=float, required=True, help="layer thickness H in d")
    p.add_argument("--b", type=float, default=PAPER_B,
                   help=f"D = b * shear_rate (default: the paper's {PAPER_B:g})")
    p.add_argument("--c", type=float, default=PAPER_C,
                   help=f"Stokes-law coefficient (default: the paper's {PAPER_C:g})")
    p.add_argument("--n-points", type=int, default=1001, help="output heights (default 1001)")
    p.add_argument("--out", required=True, help="output NetCDF path")
    args = p.parse_args(argv)
    try:
        ds = predict(
            args.theta,
            args.mass_ratio,
            args.heavy_fraction,
            args.height,
            b=args.b,
            c=args.c,
            n_points=args.n_points,
        )
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    if ds.attrs.get("dilute_warning"):
        print(f"warning: {ds.attrs['dilute_warning']}", file=sys.stderr)
    write_netcdf_atomic(ds, args.out)
    print(
        f"wrote {args.out}: theta={ds.attrs['theta_deg']:g} m_H={ds.attrs['mass_ratio']:g} "
        f"f_T={ds.attrs['heavy_fraction_total']:g} H={ds.attrs['height']:g}; "
        f"f(0)={ds.attrs['heavy_fraction_base']:.6g}, v_x(H)={ds.attrs['surface_velocity']:.6g}, "
        f"inventory error {ds.attrs['inventory_error']:.2e}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

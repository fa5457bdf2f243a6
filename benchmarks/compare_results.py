"""Compare the outputs of two runs of a scene: every NetCDF variable bit for bit, every
attribute, and the JSON/CSV/HTML outputs byte for byte, leaving out what measures wall time.

Used to show that a change of structure leaves the physics untouched: run the same scene
(e.g. ``test``, fixed seed) before and after the change, in two working directories, then

    python benchmarks/compare_results.py BEFORE/results/test AFTER/results/test

Prints one line per file (``same``/``DIFF`` with what differs) and the count; exits 1 when
anything but wall-clock quantities differs.
"""

import sys
from pathlib import Path

import numpy as np
import xarray as xr

#: variables and attributes that measure wall time (or when the file was written)
WALL = {"wall_seconds", "block_wall_seconds", "history", "date_created", "bracket_wall_seconds"}
a_root, b_root = Path(sys.argv[1]), Path(sys.argv[2])
files = sorted(p.relative_to(a_root) for p in a_root.rglob("*.nc"))
bad = 0
for rel in files:
    a, b = xr.load_dataset(a_root / rel), xr.load_dataset(b_root / rel)
    problems = []
    if set(a.variables) != set(b.variables):
        problems.append(f"variables differ: {set(a.variables) ^ set(b.variables)}")
    for name in set(a.variables) & set(b.variables):
        if name in WALL or "wall" in name:
            continue
        va, vb = a[name].values, b[name].values
        if va.dtype.kind in "fc":
            same = va.shape == vb.shape and np.array_equal(va, vb, equal_nan=True)
        else:
            same = va.shape == vb.shape and np.array_equal(va, vb)
        if not same:
            problems.append(f"{name} differs")
        if a[name].attrs != b[name].attrs:
            problems.append(f"{name} attrs differ")
    for key in set(a.attrs) | set(b.attrs):
        if key in WALL or "wall" in key:
            continue
        x, y = a.attrs.get(key), b.attrs.get(key)
        eq = (np.array_equal(np.asarray(x), np.asarray(y), equal_nan=True)
              if isinstance(x, (float, np.floating, np.ndarray)) else x == y)
        if not eq:
            problems.append(f"attr {key}: {x!r} vs {y!r}")
    bad += bool(problems)
    print(("DIFF " if problems else "same ") + str(rel), *problems[:6], sep="\n    " if problems else "")

for rel in sorted(p.relative_to(a_root) for p in a_root.rglob("*")
                  if p.suffix in (".json", ".csv", ".html") and p.is_file()):
    same = (a_root / rel).read_bytes() == (b_root / rel).read_bytes()
    print(("same " if same else "DIFF ") + str(rel) + ("" if same else "  (byte-wise; check "
          "whether only wall-clock numbers differ)"))
print(f"{len(files)} NetCDF files, {bad} differ")
sys.exit(1 if bad else 0)

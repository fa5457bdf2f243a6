"""Compare the outputs of two runs of a scene: every NetCDF variable bit for bit, every
attribute, and the JSON/CSV/HTML outputs byte for byte, leaving out what measures wall time.

Used to show that a change of structure leaves the physics untouched: run the same scene
(e.g. ``test``, fixed seed) before and after the change, in two working directories, then

    python benchmarks/compare_results.py BEFORE/results/test AFTER/results/test

A file renamed between the two (``--renamed=OLD=NEW``, paths relative to the scene folder,
e.g. ``--renamed=fits/convergence.nc=fits/error_against_run_time.nc``) is compared under its new name;
a file missing on either side is a difference.

Prints one line per file (``same``/``DIFF`` with what differs) and the count; exits 1 when
anything but wall-clock quantities differs.
"""

import json
import sys
from pathlib import Path

import numpy as np
import xarray as xr

#: variables and attributes that measure wall time (or when the file was written)
WALL = {"wall_seconds", "block_wall_seconds", "history", "date_created", "bracket_wall_seconds"}
args = [a for a in sys.argv[1:] if not a.startswith("--renamed")]
renamed = {Path(old): Path(new) for arg in sys.argv[1:] if arg.startswith("--renamed")
           for old, new in [arg.split("=", 1)[1].split("=")]}
a_root, b_root = Path(args[0]), Path(args[1])
files = sorted(p.relative_to(a_root) for p in a_root.rglob("*.nc"))
bad = 0
for rel in files:
    other = b_root / renamed.get(rel, rel)
    if not other.exists():
        bad += 1
        print(f"DIFF {rel}\n    missing in {b_root}")
        continue
    a, b = xr.load_dataset(a_root / rel), xr.load_dataset(other)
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

def json_differences(x, y, path="") -> list[str]:
    """The paths (``a.b[2]``) at which two JSON documents differ."""
    if isinstance(x, dict) and isinstance(y, dict):
        return [d for k in sorted(set(x) | set(y), key=str)
                for d in (json_differences(x.get(k), y.get(k), f"{path}.{k}") if k in x and k in y
                          else [f"{path}.{k} only in {'the first' if k in x else 'the second'}"])]
    if isinstance(x, list) and isinstance(y, list) and len(x) == len(y):
        return [d for i, (u, v) in enumerate(zip(x, y)) for d in json_differences(u, v, f"{path}[{i}]")]
    return [] if x == y else [f"{path}: {str(x)[:60]!r} vs {str(y)[:60]!r}"]


for rel in sorted(p.relative_to(a_root) for p in a_root.rglob("*")
                  if p.suffix in (".json", ".csv", ".html") and p.is_file()):
    other = b_root / renamed.get(rel, rel)
    same = other.exists() and (a_root / rel).read_bytes() == other.read_bytes()
    print(("same " if same else "DIFF ") + str(rel) + ("" if same else "  (byte-wise; check "
          "whether only wall-clock numbers differ)"))
    if not same and other.exists() and rel.suffix == ".json":
        for line in json_differences(json.loads((a_root / rel).read_text()),
                                     json.loads(other.read_text()))[:8]:
            print("    " + line)
print(f"{len(files)} NetCDF files, {bad} differ")
sys.exit(1 if bad else 0)

"""Particle configurations in the extended XYZ format, which OVITO, ASE and VMD open.

One frame is a count line, a comment line of ``key=value`` pairs and one line per particle::

    2104
    Lattice="8 0 0 0 30.1 0 0 0 8" Origin="0 -1.2 0" pbc="T F T" Time=850.0 \
Properties=species:S:1:pos:R:3:velo:R:3:radius:R:1:id:I:1 start="targeted_over"
    light 0.4310 3.2875 7.0112 1.0231 0.0011 -0.0032 0.5 1
    ...

``Lattice`` holds the three cell vectors (here the orthogonal box), ``Origin`` its lower corner
and ``pbc`` its periodic directions; OVITO reads ``species`` as the particle type, ``pos`` as
the position, ``velo`` as the velocity and ``radius`` as the radius.  A file of several frames
(e.g. both starts of a bracketed mixture) opens in OVITO as a sequence, one frame each.
Every other ``key=value`` of the comment line is kept in the frame's ``info``.

Writing goes through :func:`analysis.core.files.atomic_path`: a file is complete or absent.
"""

from __future__ import annotations

import dataclasses
import shlex
from pathlib import Path

import numpy as np

from analysis.core.files import atomic_path

#: the per-particle columns, in the order of the ``Properties`` key
PROPERTIES = "species:S:1:pos:R:3:velo:R:3:radius:R:1:id:I:1"


class ExtxyzError(ValueError):
    """A file that is not an extended XYZ file of this module's columns."""


@dataclasses.dataclass
class Frame:
    """One configuration: per-particle arrays and the box.

    ``species`` (N,) strings, ``position`` and ``velocity`` (N, 3), ``radius`` (N,),
    ``ids`` (N,) integers; ``box_low`` and ``box_high`` the box corners (3,), ``periodic``
    three booleans; ``time`` the simulated time; ``info`` further comment-line items.
    """

    species: np.ndarray
    position: np.ndarray
    velocity: np.ndarray
    radius: np.ndarray
    ids: np.ndarray
    box_low: np.ndarray
    box_high: np.ndarray
    periodic: tuple[bool, bool, bool] = (True, False, True)
    time: float = float("nan")
    info: dict = dataclasses.field(default_factory=dict)

    def __post_init__(self):
        n = len(self.species)
        shapes = {"position": (n, 3), "velocity": (n, 3), "radius": (n,), "ids": (n,),
                  "box_low": (3,), "box_high": (3,)}
        for name, shape in shapes.items():
            if np.shape(getattr(self, name)) != shape:
                raise ExtxyzError(f"frame: {name} has shape {np.shape(getattr(self, name))}, "
                                  f"expected {shape} for {n} particles")


def _comment(frame: Frame) -> str:
    size = np.asarray(frame.box_high, float) - np.asarray(frame.box_low, float)
    lattice = " ".join(f"{size[i] if i == j else 0.0:.10g}" for i in range(3) for j in range(3))
    items = [f'Lattice="{lattice}"',
             'Origin="{}"'.format(" ".join(f"{v:.10g}" for v in frame.box_low)),
             'pbc="{}"'.format(" ".join("T" if p else "F" for p in frame.periodic)),
             f"Time={frame.time:.10g}", f"Properties={PROPERTIES}"]
    for key, value in frame.info.items():
        text = str(value)
        if any(c in text for c in '"\n=') or not key.isidentifier():
            raise ExtxyzError(f"frame info {key!r}={text!r}: keys are identifiers, values "
                              "without quotes, '=' or newlines")
        items.append(f'{key}="{text}"')
    return " ".join(items)


def write_extxyz(path, frames: list[Frame]) -> None:
    """Write ``frames`` to ``path`` (one after the other; at least one)."""
    if not frames:
        raise ExtxyzError(f"{path}: no frame to write")
    lines = []
    for frame in frames:
        lines += [str(len(frame.species)), _comment(frame)]
        for s, x, v, r, i in zip(frame.species, frame.position, frame.velocity, frame.radius,
                                 frame.ids):
            if not str(s) or any(c.isspace() for c in str(s)):
                raise ExtxyzError(f"{path}: species {s!r} is empty or has blanks")
            lines.append(f"{s} {x[0]:.5f} {x[1]:.5f} {x[2]:.5f} {v[0]:.5f} {v[1]:.5f} "
                         f"{v[2]:.5f} {r:.5g} {int(i)}")
    with atomic_path(path) as tmp:
        Path(tmp).write_text("\n".join(lines) + "\n")


def _parse_comment(line: str, where: str) -> dict:
    try:
        parts = shlex.split(line)
    except ValueError as error:
        raise ExtxyzError(f"{where}: comment line does not parse ({error})") from None
    items = {}
    for part in parts:
        key, sep, value = part.partition("=")
        if not sep:
            raise ExtxyzError(f"{where}: comment item {part!r} is not key=value")
        items[key] = value
    for key in ("Lattice", "Properties"):
        if key not in items:
            raise ExtxyzError(f"{where}: comment line has no {key}")
    if items["Properties"] != PROPERTIES:
        raise ExtxyzError(f"{where}: Properties={items['Properties']}, this reader takes "
                          f"{PROPERTIES}")
    return items


def read_extxyz(path) -> list[Frame]:
    """Every frame of a file written by :func:`write_extxyz`."""
    lines = Path(path).read_text().splitlines()
    frames, k = [], 0
    while k < len(lines):
        if not lines[k].strip():
            k += 1
            continue
        try:
            n = int(lines[k])
        except ValueError:
            raise ExtxyzError(f"{path}:{k + 1}: expected a particle count, "
                              f"found {lines[k][:40]!r}") from None
        if k + 2 + n > len(lines):
            raise ExtxyzError(f"{path}: frame {len(frames)} announces {n} particles, the file "
                              f"ends after {len(lines) - k - 2}")
        items = _parse_comment(lines[k + 1], f"{path}:{k + 2}")
        rows = [line.split() for line in lines[k + 2:k + 2 + n]]
        if any(len(row) != 9 for row in rows):
            raise ExtxyzError(f"{path}: frame {len(frames)} has a particle line without 9 columns")
        numbers = np.array([row[1:8] for row in rows], dtype=float).reshape(n, 7)
        lattice = np.array(items.pop("Lattice").split(), dtype=float).reshape(3, 3)
        origin = np.array(items.pop("Origin", "0 0 0").split(), dtype=float)
        periodic = tuple(v == "T" for v in items.pop("pbc", "T T T").split())
        items.pop("Properties")
        time = float(items.pop("Time", "nan"))
        frames.append(Frame(species=np.array([row[0] for row in rows]),
                            position=numbers[:, 0:3], velocity=numbers[:, 3:6],
                            radius=numbers[:, 6], ids=np.array([int(row[8]) for row in rows]),
                            box_low=origin, box_high=origin + np.diag(lattice),
                            periodic=periodic, time=time, info=items))
        k += 2 + n
    if not frames:
        raise ExtxyzError(f"{path}: no frame")
    return frames

"""Benchmark of robust CSG: a Menger sponge to STL through procc (manifold3d) against OpenSCAD.

procc's route: the sponge is IR — a box minus a recursive declaration of holes (each level is
three bars plus 27 copies of the level below at a third of the size, declared once and
instanced), evaluated by procc.meshing and written by procc.backends.mesh as binary
STL.  The baseline is OpenSCAD 2021.01 rendering the equivalent recursive subtractive .scad
(written by this script) to STL with CGAL, in the same run.  Both results are checked against
the published volume (20/27)^n.  The target is a speed-up of at least 20x at level 3.

Level 4 is run through procc only (CGAL would take hours); its time is compared with 20 times
CGAL's level-3 time.  Also printed: the additive route (20 scaled copies of the level below).

    python benchmarks/bench_menger_csg.py            # level 3 both, level 4 procc
    python benchmarks/bench_menger_csg.py --quick    # level 2 both
"""

from __future__ import annotations

import argparse
import itertools
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from procc.backends.mesh import export_mesh
from procc.compiler import ir

P = ir.Placed

SCAD = """// Menger sponge of side 1, level {level}: the cube minus recursive holes
module cross() {{
  for (a = [[1.5, 1/3, 1/3], [1/3, 1.5, 1/3], [1/3, 1/3, 1.5]]) cube(a, center=true);
}}
module holes(n) {{
  cross();
  if (n > 1) for (x = [-1:1], y = [-1:1], z = [-1:1])
    translate([x, y, z] / 3) scale(1/3) holes(n - 1);
}}
difference() {{ cube(1, center=true); holes({level}); }}
"""


def subtractive(level: int) -> ir.Scene:
    """The sponge as IR: box minus holes_level, holes_k = 3 bars + 27 x holes_(k-1) / 3."""
    third = 1 / 3
    bars = (P(ir.Box((1.5, third, third))), P(ir.Box((third, 1.5, third))), P(ir.Box((third, third, 1.5))))
    decls = {"holes1": P(ir.Group(bars))}
    for k in range(2, level + 1):
        subs = tuple(
            P(ir.Ref(f"holes{k - 1}"), ir.translate(np.array(o) / 3) @ ir.scale(1 / 3))
            for o in itertools.product((-1, 0, 1), repeat=3)
        )
        decls[f"holes{k}"] = P(ir.Group(bars + subs))
    sponge = ir.Csg(ir.CsgOp.DIFFERENCE, (P(ir.Box((1.0, 1.0, 1.0))), P(ir.Ref(f"holes{level}"))))
    return ir.Scene(objects=(P(sponge),), declarations=decls, source=f"menger{level}.proc")


def additive(level: int) -> ir.Scene:
    """The sponge as IR: level k = union of 20 copies of level k - 1 at a third of the size."""
    keep = [np.array(p) for p in itertools.product((-1, 0, 1), repeat=3) if sum(c == 0 for c in p) < 2]
    decls = {"m0": P(ir.Box((1.0, 1.0, 1.0)))}
    for k in range(1, level + 1):
        decls[f"m{k}"] = P(
            ir.Group(tuple(P(ir.Ref(f"m{k - 1}"), ir.translate(o / 3) @ ir.scale(1 / 3)) for o in keep))
        )
    return ir.Scene(objects=(P(ir.Ref(f"m{level}")),), declarations=decls)


def stl_volume(data: bytes) -> float:
    """Signed volume of a binary STL (ASCII STL is parsed too, for OpenSCAD's output)."""
    if data[:5] == b"solid" and b"facet" in data[:300]:
        nums = re.findall(rb"vertex\s+(\S+)\s+(\S+)\s+(\S+)", data)
        tri = np.array(nums, dtype=float).reshape(-1, 3, 3)
    else:
        rec = np.frombuffer(data, offset=84, dtype=[("n", "<f4", 3), ("v", "<f4", (3, 3)), ("a", "<u2")])
        tri = rec["v"].astype(float)
    return float(np.einsum("ij,ij->i", tri[:, 0], np.cross(tri[:, 1], tri[:, 2])).sum() / 6)


def procc_run(scene: ir.Scene, out: Path) -> tuple[float, float]:
    """(wall seconds, volume) of IR -> manifold -> STL file."""
    t0 = time.perf_counter()
    data = export_mesh(scene, "stl")
    out.write_bytes(data)
    return time.perf_counter() - t0, stl_volume(data)


def openscad_run(openscad: str, level: int, tmp: Path) -> tuple[float, float, float]:
    """(wall seconds, CPU seconds, volume) of OpenSCAD rendering the level-``level`` sponge."""
    src, out = tmp / f"menger{level}.scad", tmp / f"menger{level}_cgal.stl"
    src.write_text(SCAD.format(level=level))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    run = subprocess.run([openscad, "-o", str(out), str(src)], capture_output=True, text=True)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if run.returncode != 0:
        sys.exit(f"openscad failed:\n{run.stderr}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, stl_volume(out.read_bytes())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="level 2 only (a smoke run)")
    args = ap.parse_args()
    openscad = shutil.which("openscad")
    if openscad is None:
        sys.exit("openscad is not installed: no baseline to compare with")
    level = 2 if args.quick else 3
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        t_sub, v_sub = procc_run(subtractive(level), tmp / "sub.stl")
        t_add, v_add = procc_run(additive(level), tmp / "add.stl")
        w_cgal, c_cgal, v_cgal = openscad_run(openscad, level, tmp)
        exact = (20 / 27) ** level
        print(f"Menger sponge level {level}, exact volume {exact:.9f}")
        print(f"  procc subtractive (manifold3d) : {t_sub:8.3f} s   volume {v_sub:.9f}")
        print(f"  procc additive   (manifold3d) : {t_add:8.3f} s   volume {v_add:.9f}")
        print(f"  OpenSCAD 2021.01 (CGAL)       : {w_cgal:8.3f} s   volume {v_cgal:.9f} (CPU {c_cgal:.3f} s)")
        print(f"  speed-up, subtractive vs CGAL : {w_cgal / t_sub:8.1f}x   (target >= 20x)")
        print(f"  speed-up, additive vs CGAL    : {w_cgal / t_add:8.1f}x")
        if not args.quick:
            t4, v4 = procc_run(subtractive(4), tmp / "sub4.stl")
            print(f"Menger sponge level 4, exact volume {(20 / 27) ** 4:.9f}")
            print(f"  procc subtractive (manifold3d) : {t4:8.3f} s   volume {v4:.9f}")
            t4a, v4a = procc_run(additive(4), tmp / "add4.stl")
            print(f"  procc additive   (manifold3d) : {t4a:8.3f} s   volume {v4a:.9f}")
            print(
                f"  20 x CGAL level 3             : {20 * w_cgal:8.3f} s   "
                f"(ratio {20 * w_cgal / t4:.1f}x subtractive, {20 * w_cgal / t4a:.1f}x "
                "additive; CGAL level 4 itself is far slower)"
            )


if __name__ == "__main__":
    main()

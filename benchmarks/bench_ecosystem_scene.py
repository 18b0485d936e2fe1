"""Benchmark of a whole ecosystem scene: a ~10 000-plant forest compiled to POV-Ray, its .pov
size against the same scene with every plant written inline, POV-Ray's parse memory and a render.

The inline baseline is computed exactly from the emitted text, not written: every instance line
``object { D_variant <transform> }`` of the ecosystem would become ``object { <the variant's
declared body> <transform> }``, so its size is the file size plus, per instance, the length of
that body minus the length of the identifier (a variant's own internal instancing, e.g. its
leaves, is kept as it is).  The ground is a 513 x 513 terrain when a terrain generator is
installed (procc/compiler/generators/terrain.py), else flat; the script says which.

Usage: python benchmarks/bench_ecosystem_scene.py [--quick] [--seed N] [--keep DIR]
  --quick   about 1 000 plants and a 160 x 120 render instead of 10 000 plants at 640 x 480
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import procc  # noqa: E402
from procc.compiler import generators  # noqa: E402,F401  (registers the builders)
from procc.compiler.plugin import GENERATORS  # noqa: E402

SCENE = """\
import "plants"
scene {{
  camera {{ at [0, 14, {cam_z}]  look_at [0, 4, 0]  angle 60 }}
  light  {{ at [60, 90, -40] }}
  sky    [[0.85, 0.9, 0.95], [0.42, 0.6, 0.9]]
  {ground_block}
  size 640 x 480
}}
material litter {{ color [0.36, 0.3, 0.18] }}
{terrain}
ecosystem forest {{
  area [{lo}, {lo}] to [{hi}, {hi}] {on}
  species oak {{
    model plants.tree(age: min(7, 4 + radius))
    seedlings {trees}  radius 0.3 ± 0.1  growth 0.15 ± 0.05  max_radius 3  vigor 2
    shade_tolerance 0.2
  }}
  species herb {{
    model plants.grass  seedlings {herbs}  radius 0.05 ± 0.02  growth 0.02 ± 0.01
    max_radius 0.5  shade_tolerance 0.9
  }}
  steps 60
  representatives 8
  lod [30, 60]
}}
place forest
"""


def scene_text(side: float, terrain: bool) -> str:
    """The benchmark scene: per-area seedling rates fixed (as bench_ecosystem.py's meadow), so
    a 125 x 125 area keeps about 10 000 plants."""
    scale = (side / 100.0) ** 2
    half = side / 2
    ground = (
        f"terrain hills {{ size [{side + 4:g}, 8, {side + 4:g}]  resolution 513  "
        "material litter }\n"
        "place hills"
        if terrain
        else ""
    )
    return SCENE.format(
        cam_z=-half - 12,
        lo=-half,
        hi=half,
        trees=20 * scale,
        herbs=2000 * scale,
        terrain=ground,
        on="on hills" if terrain else "",
        ground_block="" if terrain else "ground { material litter }",
    )


def declarations(pov: str) -> dict[str, str]:
    """``#declare D_name = <body>;`` bodies of the shape declarations, by identifier: one line
    ending in ``;``, or several lines up to a ``};`` line."""
    out = {}
    for m in re.finditer(r"^#declare (D_\w+) = ", pov, flags=re.M):
        start = m.end()
        line_end = pov.index("\n", start)
        if pov[start:line_end].endswith(";"):
            out[m.group(1)] = pov[start : line_end - 1]
        else:
            out[m.group(1)] = pov[start : pov.index("\n};", start) + 2]
    return out


def inline_size(pov: str, eco_ident: str) -> dict[str, int]:
    """Sizes in bytes: the whole file instanced and inline, and the plants' part of each (the
    variants' declarations plus the ecosystem's, against the ecosystem with its instances
    expanded), with the number of instance lines."""
    decls = declarations(pov)
    body = decls[eco_ident]
    grow, count, variants = 0, 0, 0
    for ident, text in decls.items():  # per declared variant: a handful
        if ident == eco_ident:
            continue
        k = len(re.findall(r"object \{ " + re.escape(ident) + r"\b", body))
        grow += k * (len(text) - len(ident))
        count += k
        variants += len(text) if k else 0
    size = len(pov.encode())
    return {
        "file": size,
        "file_inline": size + grow,
        "instances": count,
        "plants": variants + len(body),
        "plants_inline": len(body) + grow,
    }


def run_povray(pov: Path, size: tuple[int, int], out: Path) -> tuple[float, int | None, str]:
    """Render with POV-Ray under /usr/bin/time -v: (seconds, peak RSS bytes, POV's parse time)."""
    cmd = [
        "povray",
        f"+I{pov.name}",
        f"+O{out.name}",
        f"+W{size[0]}",
        f"+H{size[1]}",
        "+A0.3",
        "+AM1",
        "-D",
        "+WT2",
        "+Q9",
    ]
    full = ["/usr/bin/time", "-v", *cmd] if os.path.exists("/usr/bin/time") else cmd
    t0 = time.perf_counter()
    proc = subprocess.run(full, cwd=pov.parent, capture_output=True, text=True)
    seconds = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"povray failed:\n{proc.stderr[-2000:]}")
    rss = re.search(r"Maximum resident set size \(kbytes\): (\d+)", proc.stderr)
    parse = re.search(r"Parse Time:.*\(([\d.]+) seconds\)", proc.stderr)
    note = f"POV-Ray's own parse time {float(parse.group(1)):.1f} s" if parse else ""
    return seconds, int(rss.group(1)) * 1024 if rss else None, note


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="~1000 plants, 160x120 render")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--keep", help="folder to keep the .pov and the rendered still in")
    args = ap.parse_args()
    side = 40.0 if args.quick else 125.0
    render_size = (160, 120) if args.quick else (640, 480)
    terrain = "terrain" in GENERATORS
    folder = Path(args.keep or tempfile.mkdtemp(prefix="bench_eco_"))
    folder.mkdir(parents=True, exist_ok=True)
    src = folder / "forest.proc"
    src.write_text(scene_text(side, terrain))
    ground = "a 513 x 513 terrain" if terrain else "flat ground (no terrain generator installed)"
    print(f"ecosystem scene: {side:g} x {side:g} area on {ground}, seed {args.seed}")

    t0 = time.perf_counter()
    try:
        scene = procc.build(str(src), seed=args.seed)
    except procc.ProcError as err:
        if not terrain:
            raise
        print(f"  the terrain could not be built ({err.message}); falling back to flat ground")
        terrain = False
        src.write_text(scene_text(side, False))
        t0 = time.perf_counter()
        scene = procc.build(str(src), seed=args.seed)
    t_build = time.perf_counter() - t0
    pov_path = folder / "forest.pov"
    t1 = time.perf_counter()
    procc.write(scene, str(pov_path))
    t_emit = time.perf_counter() - t1
    st = {s["name"]: s for s in scene.stats}["forest"]
    pov = pov_path.read_text()
    sz = inline_size(pov, "D_forest")
    decls = declarations(pov)
    ground_bytes = len(decls.get("D_hills", "").encode())
    print(
        f"  plants {st['plants']} ({', '.join(f'{k} {v}' for k, v in st['species'].items())}), "
        f"{st['variants']} declared variants, {sz['instances']} instance lines"
    )
    print(
        f"  compile: build {t_build:.2f} s + write .pov {t_emit:.2f} s = "
        f"{t_build + t_emit:.2f} s (target < 120 s)"
    )
    print(
        f"  .pov size {sz['file'] / 2**20:.2f} MiB (target < 100 MB)"
        + (f", of which the terrain mesh {ground_bytes / 2**20:.2f} MiB" if terrain else "")
    )
    print("  inline baseline (computed exactly from the text, not written):")
    print(
        f"    plants: {sz['plants'] / 2**20:.2f} MiB instanced vs "
        f"{sz['plants_inline'] / 2**20:.1f} MiB inline: ratio 1 / "
        f"{sz['plants_inline'] / sz['plants']:.0f}"
    )
    print(
        f"    whole file: {sz['file'] / 2**20:.2f} MiB vs {sz['file_inline'] / 2**20:.1f} MiB: "
        f"ratio 1 / {sz['file_inline'] / sz['file']:.1f}"
    )

    t_parse, rss, note = run_povray(pov_path, (64, 48), folder / "parse.png")
    mem = f"{rss / 2**20:.0f} MiB peak RSS" if rss is not None else "RSS unavailable"
    print(
        f"  POV-Ray parse + 64x48 render: {t_parse:.1f} s, {mem} (target < 4 GB)"
        + (f"; {note}" if note else "")
    )
    t_render, rss_r, _ = run_povray(pov_path, render_size, folder / "forest.png")
    mem_r = f", {rss_r / 2**20:.0f} MiB peak RSS" if rss_r is not None else ""
    print(f"  POV-Ray render {render_size[0]}x{render_size[1]}: {t_render:.1f} s{mem_r}")
    if not args.keep:
        shutil.rmtree(folder, ignore_errors=True)


if __name__ == "__main__":
    main()

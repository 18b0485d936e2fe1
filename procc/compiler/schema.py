"""Check stage data: which properties each block accepts, and which take option words.

The blocks of the scene and of materials are declared here; every generator kind declares its
own block where it is built (``declare(...)`` in procc/compiler/generators/), and
:func:`block` finds either.  A schema maps a property word to None (a plain property) or to the
schema of its ``{ }`` block.  A block's *symbolic* properties take an option word or a
reference as their first value (``ground { material m }``, ``method triangles``), checked by
the evaluator against its choices, not looked up as a variable.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from procc.compiler.generators import KINDS, MODULES, Schema

_FINISH = ["color", "transmit", "filter", "ambient", "diffuse", "specular", "roughness", "phong",
           "reflection", "metallic", "ior", "translucency", "emission", "image", "bumps", "scale"]
# `image SRC [on xy|xz|yz] [tiled|once|mirror]` with `scale`, `rotate` and `translate` of the image;
# `render pov "SDL"`: raw POV-Ray SDL (compiler/povraw.py checks it)
MATERIAL: Schema = {k: None for k in _FINISH + ["rotate", "translate", "render"]}

CAMERA: Schema = {"at": None, "look_at": None, "angle": None, "orthographic": None,
                  "fit": None, "view": None, "from": None, "margin": None}
LIGHT: Schema = {"at": None, "color": None, "shadows": None, "area": None}
SCENE: Schema = {
    "camera": CAMERA, "light": LIGHT, "sky": None, "ground": {"material": None},
    "size": None, "antialias": None, "quality": None, "seed": None, "frames": None, "fps": None,
    "render": None,     # `render pov "SDL"`, `render pov include "file.inc"`
}

#: Option-word properties outside generator blocks: the scene's `ground` and `material`, a
#: light's `area`, a place's `texture`, a material's `image`, a camera's `fit` and `view`.
SYMBOLIC: frozenset[str] = frozenset({"ground", "material", "area", "texture", "image", "fit",
                                      "view"})


@dataclass(frozen=True)
class BlockInfo:
    """What the checker and the property reader need of one declaration's block."""

    schema: Schema
    symbolic: frozenset[str] = SYMBOLIC
    runtime: dict[tuple[str, str], frozenset[str]] = field(default_factory=dict)


#: `render`'s option words (`render pov include "x.inc"`) are words, not names to look up
_RAW = frozenset({"render"})
_MATERIAL = BlockInfo(MATERIAL, SYMBOLIC | _RAW)
SCENE_BLOCK = BlockInfo(SCENE, SYMBOLIC | _RAW)


def declaration_kinds() -> list[str]:
    """Every declaration keyword: `material` and the generator kinds."""
    return ["material"] + [k for cols in MODULES.values() for k in cols[0]]


def block(kind: str) -> BlockInfo:
    """The block of a declaration of ``kind`` (imports the generator module that declares it)."""
    if kind == "material":
        return _MATERIAL
    k = KINDS[kind]
    return BlockInfo(k.schema, SYMBOLIC | k.symbolic, dict(k.runtime))


def all_schemas() -> dict[str, Schema]:
    """The schema of every declaration kind (imports every generator module)."""
    return {kind: block(kind).schema for kind in declaration_kinds()}

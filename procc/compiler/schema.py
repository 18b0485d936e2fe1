"""Check stage data: which properties each block accepts, and which take option words.

A schema maps a property word to None (a plain property) or to the schema of its `{ }` block.
``SYMBOLIC`` lists properties whose first value is an option word or a reference (checked by
the evaluator against its choices), not a variable.
"""

from __future__ import annotations

Schema = dict[str, "Schema | None"]

_FINISH = ["color", "transmit", "filter", "ambient", "diffuse", "specular", "roughness", "phong",
           "reflection", "metallic", "ior", "translucency", "emission", "image", "bumps", "scale"]
MATERIAL: Schema = {k: None for k in _FINISH}

CAMERA: Schema = {"at": None, "look_at": None, "angle": None, "orthographic": None}
LIGHT: Schema = {"at": None, "color": None, "shadows": None, "area": None}
SCENE: Schema = {
    "camera": CAMERA, "light": LIGHT, "sky": None, "ground": {"material": None},
    "size": None, "antialias": None, "quality": None, "seed": None,
}

LSYSTEM: Schema = {k: None for k in (
    "axiom", "iterations", "angle", "step", "width", "width_decay", "length_scale", "tropism",
    "elasticity", "palette", "modules", "branches", "ignore", "consider", "rules", "interpret",
    "decompose", "homomorphism", "define", "seed", "material", "surface")}
LSYSTEM["material"] = {}

SURFACE: Schema = {k: None for k in ("points", "material", "color", "scale", "shape")}

IFS: Schema = {k: None for k in ("base", "depth", "maps", "maps2d", "maps3d", "points", "method",
                                  "point_radius", "seed", "material", "levels", "width")}
IFS["maps"] = {k: None for k in ("scale", "translate", "rotate", "matrix", "p", "at")}

ESCAPE: Schema = {k: None for k in ("kind", "center", "width", "iterations", "resolution",
                                     "palette", "smooth", "c", "power", "seed", "material")}
TERRAIN: Schema = {k: None for k in ("size", "resolution", "height", "material", "seed", "erosion",
                                      "water", "smooth", "export", "method", "levels",
                                      "roughness")}
TERRAIN["material"] = {}
TERRAIN["erosion"] = {k: None for k in ("kind", "iterations", "rate", "talus", "rain",
                                         "solubility", "evaporation", "capacity")}
PLANET: Schema = {k: None for k in ("radius", "faults", "amplitude", "subdivisions", "seed",
                                     "material", "water")}
CLOUD: Schema = {k: None for k in ("size", "density", "resolution", "seed", "color", "material")}
ROCK: Schema = {k: None for k in ("size", "roughness", "depth", "seed", "material", "amplitude",
                                   "smooth")}
LIGHTNING: Schema = {k: None for k in ("path", "levels", "roughness", "amplitude", "branches",
                                        "width", "color", "material", "seed")}

# `force drag 0.02` and `material water` reach the checker as `force` + `drag 0.02` and
# `material` + `water` (both words are property keywords); gen_particles joins them again.
_FORCES = ["force", "collide", "integrator", "dt", "duration", "seed", "material", "scale",
           "drag", "water"]
EMITTER: Schema = {k: None for k in ("rate", "count", "lifetime", "velocity", "speed", "mass",
                                     "size", "color", "inherit", "seed", "spawn")}
EMITTER["spawn"] = EMITTER          # sub-emitters nest: spawn on death { … spawn … }
COLLIDE: Schema = {"restitution": None, "friction": None, "kill": None, "radius": None}
PARTICLES: Schema = {k: None for k in _FORCES + ["render", "spawn", "emitter", "speed", "radius",
                                                 "damping", "pin", "color_by", "height"]}
PARTICLES["emitter"] = EMITTER
PARTICLES["collide"] = COLLIDE
PARTICLES["spawn"] = EMITTER
# `pin center` reaches the checker as `pin` + `center` (a property word) and is joined again.
CLOTH: Schema = {k: None for k in _FORCES + ["grid", "shape", "spacing", "at", "axes", "pin",
                                             "springs", "stretch_limit", "mass", "substeps",
                                             "color", "center", "pressure"]}
CLOTH["springs"] = {k: None for k in ("structural", "shear", "bend", "damping")}
CLOTH["collide"] = COLLIDE
SPECIES: Schema = {k: None for k in ("model", "seedlings", "radius", "growth", "max_radius",
                                     "vigor", "shade_tolerance", "old_age", "prefer_height",
                                     "prefer_slope", "density", "material",
                                     "seed_steps", "spacing", "image")}
# `image` only as in `density image("map.png")`: the word after an empty `density` (see
# gen_ecosystem.image_calls).
ECOSYSTEM: Schema = {k: None for k in ("area", "species", "steps", "representatives", "seed",
                                       "lod", "density", "image")}
ECOSYSTEM["species"] = SPECIES

DECLS: dict[str, Schema] = {
    "material": MATERIAL, "lsystem": LSYSTEM, "surface": SURFACE, "ifs": IFS, "escape": ESCAPE,
    "terrain": TERRAIN, "planet": PLANET, "cloud": CLOUD, "rock": ROCK, "particles": PARTICLES,
    "cloth": CLOTH, "ecosystem": ECOSYSTEM, "lightning": LIGHTNING,
}

# Properties whose first value is an option word or a reference, not a variable.
SYMBOLIC: set[str] = {
    "branches", "method", "kind", "palette", "integrator", "force", "render", "material", "model",
    "pin", "collide", "emitter", "ground", "shape", "base", "spawn", "area", "species", "erosion",
    "image", "texture", "modules", "color_by",
}

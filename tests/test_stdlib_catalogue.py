"""docs/stdlib.md is the catalogue of the stdlib as it is (scripts/stdlib-catalogue)."""

from __future__ import annotations

import subprocess
import sys

from conftest import ROOT


def test_the_catalogue_is_up_to_date() -> None:
    done = subprocess.run([sys.executable, str(ROOT / "scripts" / "stdlib-catalogue"), "--check"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr


def test_the_catalogue_names_every_member() -> None:
    text = (ROOT / "docs" / "stdlib.md").read_text()
    for module in ("plants", "materials", "fractals", "landscapes", "effects"):
        assert f"## {module}" in text
    for member in ("plants.bush", "plants.ternary", "materials.bark", "fractals.menger_sponge",
                   "landscapes.alps", "effects.firework"):
        assert f"`{member}`" in text

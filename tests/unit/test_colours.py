"""sRGB hex colours decode to the linear colours procc computes with."""

from __future__ import annotations

import pytest

from conftest import ProcFile, run_procc


@pytest.mark.parametrize("text, want", [
    ('rgb "#ff0000"', [1, 0, 0]), ('rgb "#000"', [0, 0, 0]),
    ('rgb "#808080"', [0.2158605001138992] * 3),                 # ((128/255 + 0.055) / 1.055)^2.4
    ('rgb "#0a0a0a"', [10 / 255 / 12.92] * 3),                   # the linear toe: c / 12.92
    ('"#fff"', None),                                           # a bare string stays a string
])
def test_hex_is_srgb_decoded_to_linear(text: str, want: list[float] | None) -> None:
    done = run_procc("eval", text)
    assert done.returncode == 0, done.stderr
    if want is None:
        assert done.stdout.strip() == '"#fff"'
        return
    got = [float(x) for x in done.stdout.strip().strip("[]").split(",")]
    assert got == pytest.approx(want, rel=1e-14, abs=1e-300)


def test_a_colour_property_takes_a_hex_string(proc_file: ProcFile, tmp_path) -> None:  # noqa: ANN001
    proc_file('material m { color "#808080" }\nplace sphere(1) material m\n')
    done = run_procc("scene.proc", "-o", "s.pov", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert "rgbft <0.2158605001, 0.2158605001, 0.2158605001, 0, 0>" in (tmp_path / "s.pov").read_text()
    proc_file('material m { color "#80808" }\nplace sphere(1) material m\n')
    done = run_procc("check", "scene.proc", cwd=tmp_path)
    assert done.returncode == 1 and "scene.proc:1:20: error: bad colour '#80808'" in done.stderr

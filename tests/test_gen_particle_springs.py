"""Binary and local pair forces of particle systems through the language: `force spring a b k
rest` (the oscillator period of VALUES.md, rest lengths taken from the first distance, lists of
springs, stiff springs under the implicit integrator), `force connect` (a soft body that keeps
its momentum and shape) and `force repel` (a soft elastic collision on the neighbour grid,
conserving momentum and energy), with their errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import procc
from procc.errors import EvalError, ProcError, ProcErrors


def _state(tmp_path: Path, body: str) -> tuple[object, dict]:
    path = tmp_path / "s.proc"
    path.write_text(f"particles p {{\n{body}\n}}\nplace p\n", encoding="utf-8")
    built = procc.evaluator(str(path)).built["p"]
    return built.extra["state"], built.stats


# VALUES.md: m = 0.5, k = 20 gives the period 2π √(m/k) = 0.993459 s.  Particle 0 is so heavy
# that it stays put; particle 1 starts 0.2 beyond the rest length 0.5.
OSCILLATOR = """
  emitter point(center: [0, 0, 0]) {{ count 1  mass 1e12 }}
  emitter point(center: [0.7, 0, 0]) {{ count 1  mass 0.5 }}
  force {spring}
  integrator {integrator}  dt 1/{rate}  duration {duration}
"""
PERIOD = 2 * math.pi * math.sqrt(0.5 / 20)


def test_period_of_the_spring_mass_oscillator(tmp_path: Path) -> None:
    assert PERIOD == pytest.approx(0.993459, abs=1e-6)
    half, _ = _state(tmp_path, OSCILLATOR.format(spring="spring 0 1 20 0.5", integrator="rk4",
                                                 rate=2000, duration=PERIOD / 2))
    assert half.x[1, 0] == pytest.approx(0.3, abs=1e-6)          # the far turning point
    full, _ = _state(tmp_path, OSCILLATOR.format(spring="spring 0 1 20 0.5", integrator="rk4",
                                                 rate=2000, duration=PERIOD))
    assert full.x[1, 0] == pytest.approx(0.7, abs=1e-6)
    assert abs(full.v[1, 0]) < 1e-4


def test_call_form_and_damping_decay_the_amplitude(tmp_path: Path) -> None:
    # damping c: the amplitude decays as exp(-c t / (2 m)) for a light damping
    res, _ = _state(tmp_path, OSCILLATOR.format(
        spring="spring(a: 0, b: 1, k: 20, rest: 0.5, damping: 0.1)", integrator="rk4",
        rate=2000, duration=PERIOD * 4))
    expected = 0.2 * math.exp(-0.1 * 4 * PERIOD / (2 * 0.5))
    assert res.x[1, 0] - 0.5 == pytest.approx(expected, rel=2e-3)


def test_damping_option_after_the_word_form(tmp_path: Path) -> None:
    res, _ = _state(tmp_path, OSCILLATOR.format(spring="spring 0 1 20 0.5  damping 0.1",
                                                integrator="rk4", rate=2000,
                                                duration=PERIOD * 4))
    assert res.x[1, 0] - 0.5 == pytest.approx(0.2 * math.exp(-0.4 * PERIOD), rel=2e-3)


def test_rest_length_defaults_to_the_first_distance(tmp_path: Path) -> None:
    res, _ = _state(tmp_path, OSCILLATOR.format(spring="spring 0 1 20", integrator="rk4", rate=500,
                                                duration=1))
    np.testing.assert_allclose(res.x[1], [0.7, 0, 0], atol=1e-12)


def test_implicit_integrator_keeps_a_stiff_spring_stable(tmp_path: Path) -> None:
    # k/m = 2e6: explicit Euler at dt = 1/100 diverges (dt > 2/ω); backward Euler damps it
    text = OSCILLATOR.replace("mass 0.5", "mass 1e-5")
    res, _ = _state(tmp_path, text.format(spring="spring 0 1 20 0.5", integrator="implicit", rate=100,
                                          duration=1))
    assert res.x[1, 0] == pytest.approx(0.5, abs=1e-3)
    with pytest.raises(EvalError, match="diverged"):
        _state(tmp_path, text.format(spring="spring 0 1 20 0.5", integrator="euler", rate=100,
                                     duration=10))


def test_lists_make_a_chain_of_springs(tmp_path: Path) -> None:
    # a hanging chain of three light links under a pinned top particle: in
    # equilibrium each spring carries the weight below it, so it stretches by (n m g) / k
    body = """
      emitter point(center: [0, 0, 0])    { count 1 }
      pin 0
      emitter point(center: [0, -0.1, 0]) { count 1  mass 0.01 }
      emitter point(center: [0, -0.2, 0]) { count 1  mass 0.01 }
      emitter point(center: [0, -0.3, 0]) { count 1  mass 0.01 }
      force spring [0, 1, 2] [1, 2, 3] 10 0.1  damping 0.05
      force gravity [0, -9.81, 0]
      integrator implicit  dt 1/100  duration 20"""
    res, _ = _state(tmp_path, body)
    stretch = np.array([3, 2, 1]) * 0.01 * 9.81 / 10
    expected = -np.cumsum(0.1 + stretch)
    np.testing.assert_allclose(res.x[1:, 1], expected, atol=1e-6)


def test_connect_makes_a_soft_body_that_keeps_its_momentum(tmp_path: Path) -> None:
    body = """
      emitter box(center: [0, 0, 0], size: [0.4, 0.4, 0.4]) {{
        count 120  mass 0.01  velocity [1, 0, 0] + [rand(-0.3, 0.3), rand(-0.3, 0.3), 0] }}
      force connect(radius: 0.15, k: 5, damping: 0.01)
      integrator {integrator}  dt 1/500  duration 0.5"""
    for integrator in ("rk4", "implicit"):
        res, _ = _state(tmp_path, body.format(integrator=integrator))
        start, _ = _state(tmp_path, body.format(integrator=integrator).replace("duration 0.5",
                                                                               "duration 1/500"))
        # internal forces only: total momentum is what the particles were born with
        p0 = np.sum(start.m[:, None] * start.v, axis=0)
        np.testing.assert_allclose(np.sum(res.m[:, None] * res.v, axis=0), p0, atol=1e-9)
        # held together: the spread around the centre of mass stays close to the box's
        spread = np.linalg.norm(res.x - res.x.mean(axis=0), axis=1).max()
        assert 0.15 < spread < 0.45


def test_repel_is_a_soft_elastic_collision(tmp_path: Path) -> None:
    # VALUES.md's elastic collision in the centre-of-mass-free frame: masses 1 and 3 at +1
    # and -1 leave at -2 and 0 (momentum -2 and kinetic energy 2 are conserved)
    body = """
      emitter point(center: [-0.5, 0, 0]) { count 1  velocity [1, 0, 0] }
      emitter point(center: [0.5, 0, 0]) { count 1  velocity [-1, 0, 0]  mass 3 }
      force repel(radius: 0.2, strength: 500)
      integrator rk4  dt 1/4000  duration 1"""
    res, _ = _state(tmp_path, body)
    np.testing.assert_allclose(res.v[:, 0], [-2.0, 0.0], atol=1e-5)
    assert np.sum(res.m * res.v[:, 0]) == pytest.approx(-2.0, abs=1e-12)
    assert 0.5 * np.sum(res.m * res.v[:, 0] ** 2) == pytest.approx(2.0, abs=1e-5)


def test_repel_spreads_a_crowd_apart(tmp_path: Path) -> None:
    body = """
      emitter box(center: [0, 0, 0], size: [0.2, 0.2, 0.2]) {{ count 200  mass 0.01 }}
      {force}
      force drag 0.05
      integrator rk4  dt 1/1000  duration 0.5"""
    res, _ = _state(tmp_path, body.format(force="force repel(radius: 0.1, strength: 2)"))
    d = np.linalg.norm(res.x[:, None] - res.x[None], axis=2)[np.triu_indices(200, 1)]
    assert d.min() > 0.05                          # no two left right on top of each other
    still, _ = _state(tmp_path, body.format(force=""))
    assert np.ptp(res.x, axis=0).min() > 1.5 * np.ptp(still.x, axis=0).max()


@pytest.mark.parametrize("force, message", [
    ("spring 0 0 20", "joins two different particles"),
    ("spring 0 5 20", "particle 5 is never born"),
    ("spring [0, 1] [1, 0, 0] 20", "a has 2 ids and b has 3"),
    ("spring(a: -1, b: 0, k: 20)", "must be a particle id"),
    ("spring 0.5 1 20", "must be a particle id"),
    ("spring 0 1", "needs 'k'"),
    ("spring 0 1 20 (-1)", "rest must be ≥ 0"),
    ("spring(a: 0, b: 1, k: 20, length: 1)", "has no parameter 'length'"),
    ("connect(radius: 0, k: 1)", "radius must be > 0"),
    ("repel(radius: 0.1, strength: -1)", "strength must be"),
])
def test_errors_name_the_force(tmp_path: Path, force: str, message: str) -> None:
    body = f"""
      emitter point {{ count 2 }}
      force {force}
      integrator rk4  dt 1/100  duration 0.1"""
    with pytest.raises(ProcError) as err:
        _state(tmp_path, body)
    e = err.value.errors[0] if isinstance(err.value, ProcErrors) else err.value
    assert message in e.message + " " + (e.hint or "")
    assert e.span is not None and e.span.line == 4


# ---- a terrain as a collider --------------------------------------------------------------------

TERRAIN = """
terrain hills {{ size [10, 2, 10]  resolution 33  height 0.5 + 0.5 * sin(360 * x) * cos(180 * z) }}
particles p {{
  emitter box(center: [0, 3, 0], size: [9, 0.1, 9]) {{ count 300 }}
  force gravity [0, -9.81, 0]
  collide hills {{ {body} }}
  integrator rk4  dt 1/240  duration 1.5
}}
place p
"""


def _terrain_state(tmp_path: Path, body: str) -> tuple[object, object]:
    path = tmp_path / "t.proc"
    path.write_text(TERRAIN.format(body=body), encoding="utf-8")
    ev = procc.evaluator(str(path))
    return ev.built["p"].extra["state"], ev.built["hills"].extra["sampler"]


def test_particles_land_on_a_terrain_and_stay_on_it(tmp_path: Path) -> None:
    res, sampler = _terrain_state(tmp_path, "restitution 0.2  friction 0.5")
    assert res.x.shape[0] == 300
    ground = sampler.height(res.x[:, 0], res.x[:, 2])
    assert np.all(res.x[:, 1] >= ground - 1e-9)
    # they fell 1-3 m and are now on the ground, not hovering above it
    assert np.median(res.x[:, 1] - ground) < 0.05


def test_a_terrain_kill_collider_removes_what_reaches_it(tmp_path: Path) -> None:
    res, _ = _terrain_state(tmp_path, "kill on")
    assert res.x.shape[0] == 0


def test_a_declared_rock_is_a_collider(tmp_path: Path) -> None:
    # a particle dropped on a rock comes to rest on it instead of falling through
    path = tmp_path / "r.proc"
    path.write_text("rock stone { size 1 }\nparticles p {\n"
                    "  emitter point(center: [0, 3, 0]) { count 1 }\n  force gravity\n"
                    "  collide stone { restitution 0  friction 1 }\n  dt 1/200  duration 1.2\n}\n"
                    "place p\n", encoding="utf-8")
    state = procc.evaluator(str(path)).built["p"].extra["state"]
    assert 0.4 < state.x[0][1] < 0.5 and abs(state.v[0][1]) < 1e-6


def test_a_pinned_particle_is_an_immovable_wall_for_collisions(tmp_path: Path) -> None:
    # equal masses: against a free particle the mover would stop; against a pinned one it
    # bounces straight back, and the pinned one (born with a velocity) stays at rest
    body = """
      emitter point(center: [-0.5, 0, 0]) { count 1  velocity [2, 0, 0] }
      emitter point(center: [0, 0, 0]) { count 1  velocity [0, 5, 0] }
      pin 1
      collide self { restitution 1  radius 0.05 }
      integrator euler  dt 1/1000  duration 0.5"""
    res, _ = _state(tmp_path, body)
    np.testing.assert_allclose(res.v, [[-2, 0, 0], [0, 0, 0]], atol=1e-12)
    np.testing.assert_array_equal(res.x[1], [0.0, 0.0, 0.0])


def test_huge_particle_ids_are_refused(tmp_path: Path) -> None:
    with pytest.raises(EvalError, match="must be a particle id"):
        _state(tmp_path, "emitter point { count 2 }\n  force spring(a: 0, b: 1e30, k: 1)")

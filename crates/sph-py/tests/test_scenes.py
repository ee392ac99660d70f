"""Scenes from Python: the built-ins, files, particle counts, parameters, and the errors a
bad scene raises (ValueError with the message `sph run` prints)."""

import re

import pytest

import sph


def test_the_builtin_scenes_load_with_their_particles():
    assert sph.builtin_scenes() == ["dam_break", "still_water", "drop", "original", "dam_break_obstacle", "wave_tank", "stirrer", "torus_drop"]
    dam = sph.Scene.builtin("dam_break")
    # Martin & Moyce's column: 20 × 40 × 6 lattice sites at the default spacing.
    assert dam.particle_count == 20 * 40 * 6
    assert dam.spacing == pytest.approx(0.005)
    assert dam.h == pytest.approx(0.01)
    assert dam.box_min == (0.0, 0.0, 0.0)
    assert dam.box_max[0] == pytest.approx(0.8)
    assert 1e-5 < dam.dt < 1e-3
    assert dam.mass == pytest.approx(1000 * 0.005**3 / 1.034, rel=0.01)


def test_a_particle_count_rescales_the_spacing():
    base = sph.Scene.builtin("still_water")
    for n in (3000, 20000):
        s = sph.Scene.builtin("still_water", particles=n)
        assert abs(s.particle_count / n - 1) < 0.2, (n, s.particle_count)
        # The spacing scales with the cube root of the count; h with it.
        ratio = (base.particle_count / s.particle_count) ** (1 / 3)
        assert s.spacing / base.spacing == pytest.approx(ratio, rel=0.1)
        assert s.h / s.spacing == pytest.approx(base.h / base.spacing, rel=1e-5)
    assert base.with_particles(3000).particle_count == sph.Scene.builtin(
        "still_water", particles=3000
    ).particle_count


def test_a_scene_file_loads_with_a_particle_override(tmp_path):
    text = sph.builtin_scene_toml("drop").replace('name = "drop"', 'name = "my_drop"')
    path = tmp_path / "my_drop.toml"
    path.write_text(text)
    s = sph.Scene.load(path, particles=2500)
    assert s.name == "my_drop"
    assert abs(s.particle_count / 2500 - 1) < 0.2
    assert sph.Scene.load(str(path)).particle_count == sph.Scene.builtin("drop").particle_count
    back = sph.Scene.from_toml(s.to_toml())
    assert back.particle_count == s.particle_count and back.spacing == s.spacing


def test_a_bad_scene_file_raises_value_error_naming_file_line_and_key(tmp_path):
    path = tmp_path / "bad.toml"
    path.write_text('name = "t"\n[params]\nspacing = 0.01\nsmoothing = 2\n')
    with pytest.raises(ValueError) as e:
        sph.Scene.load(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}:4:1:"), msg
    assert "unknown field `smoothing`" in msg


def test_shapes_outside_the_box_and_unknown_names_are_refused():
    text = sph.builtin_scene_toml("drop")
    # The drop scene's pool block, pushed past the box's upper x.
    bad = re.sub(r"^max = \[[^\]]*\]", "max = [9.0, 0.05, 0.3]", text, count=1, flags=re.M)
    assert bad != text
    with pytest.raises(ValueError, match="block 0"):
        sph.Scene.from_toml(bad, path="drop.toml")
    with pytest.raises(ValueError, match=r"no built-in scene named 'nope' \(known: dam_break"):
        sph.Scene.builtin("nope")
    with pytest.raises(ValueError, match="cannot read scene file"):
        sph.Scene.load("no/such/scene.toml")
    with pytest.raises(ValueError, match="at least 1"):
        sph.Scene.builtin("drop", particles=0)


def test_parameters_change_through_the_scene_files_rules():
    s = sph.Scene.builtin("drop", particles=600)
    c = s.with_params(formulation="classic", viscosity=0.2, gravity=(0, -5, 0), dt=2e-5)
    assert c.params["formulation"] == "classic"
    assert c.params["viscosity"] == pytest.approx(0.2)
    assert c.params["gravity"] == [0.0, -5.0, 0.0]
    assert c.dt == pytest.approx(2e-5)
    # dt=None: chosen from the stability limits again.
    assert c.with_params(dt=None).dt != pytest.approx(2e-5)
    assert s.params["formulation"] == "consistent", "the original scene is unchanged"
    with pytest.raises(ValueError, match="unknown field `smoothing`"):
        s.with_params(smoothing=2.0)
    with pytest.raises(ValueError, match=r"parameter `viscosity` = -1 is outside"):
        s.with_params(viscosity=-1)
    with pytest.raises(ValueError, match="3 numbers"):
        s.with_params(gravity=[0, -9.81])
    with pytest.raises(ValueError, match="past the CFL stability limit"):
        s.with_params(dt=1.0)
    with pytest.raises(ValueError, match="cannot use a value of type dict"):
        s.with_params(viscosity={"a": 1})

"""Scene files are validated at load: each error names the field, its value and the range."""

import pytest

from flexland_env.config import ConfigError, load_scene


def write(tmp_path, text):
    path = tmp_path / "scene.yaml"
    path.write_text(text)
    return path


def test_default_scene_is_the_builtin_body_with_bennu_numbers():
    scene = load_scene()
    assert scene.asteroid.shape_file is None and scene.asteroid.shape is None
    assert scene.asteroid.body == "synthetic-bennu-top"
    assert scene.asteroid.effective_gm == pytest.approx(4.892)
    assert scene.asteroid.spin_rate == pytest.approx(4.0626e-4, rel=1e-4)


def test_relative_shape_file_is_taken_from_the_scene_folder(tmp_path, bennu_radar_path):
    (tmp_path / "b.obj").write_bytes(bennu_radar_path.read_bytes())
    scene = load_scene(write(tmp_path, "asteroid:\n  shape_file: b.obj\n"))
    assert scene.asteroid.shape_file == str((tmp_path / "b.obj").resolve())


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("asteroid:\n  gravity:\n    model: newton\n", r"asteroid.gravity.model='newton': must be one of"),
        ("asteroid:\n  gm: -4.9\n", r"asteroid.gm=-4.9: must be a finite number > 0"),
        ("asteroid:\n  gm: 4.9\n  density: 1190\n", r"asteroid.density=1190: must be left out"),
        ("asteroid:\n  surface:\n    degree: 99\n", r"asteroid.surface.degree=99: must be an integer in \[0, 60\]"),
        ("asteroid:\n  shape_file: missing.obj\n", r"asteroid.shape_file=.*missing.obj'?: must be an existing file"),
        ("asteroid:\n  shape: bennu\n", r"asteroid.shape='bennu': must be one of \['bennu-radar', 'synthetic-bennu-top'\]"),
        ("asteroid:\n  shape: bennu-radar\n  shape_file: scene.yaml\n",
         r"asteroid.shape_file=.*scene.yaml'?: must be left out when asteroid.shape is given"),
        ("asteroid:\n  spin: 3\n", r"asteroid: unknown field 'spin'; allowed"),
        ("astroid: {}\n", r"scene: unknown field 'astroid' \(did you mean 'asteroid'\?\)"),
        ("asteroid: [1, 2]\n", r"asteroid: expected a mapping"),
        ("asteroid: {gm: [}\n", r"not valid YAML"),
    ],
)
def test_bad_scene_fails_at_load_naming_the_field(tmp_path, text, message):
    with pytest.raises(ConfigError, match=message):
        load_scene(write(tmp_path, text))


def test_the_paper_scenes_land_on_the_radar_model_and_the_body_can_be_swapped(tmp_path, bennu_radar_path):
    for name in ("paper_silicone", "paper_vulcanised_rubber", "paper_polyurethane", "paper_steel", "paper_dome"):
        assert load_scene(name).asteroid.body == "bennu-radar", name
    # an override of one of shape and shape_file clears the other
    synthetic = load_scene("paper_silicone", {"asteroid.shape": "synthetic-bennu-top"}).asteroid
    assert (synthetic.shape, synthetic.body) == ("synthetic-bennu-top", "synthetic-bennu-top")
    from_file = load_scene("paper_silicone", {"asteroid.shape_file": str(bennu_radar_path)}).asteroid
    assert from_file.shape is None and from_file.body == str(bennu_radar_path.resolve())
    with pytest.raises(ConfigError, match="must be left out when asteroid.shape is given"):
        load_scene("paper_silicone", {"asteroid.shape": "bennu-radar", "asteroid.shape_file": str(bennu_radar_path)})


def test_the_paper_literal_scene_is_the_silicone_landing_with_the_papers_integrator():
    literal, silicone = load_scene("paper_literal"), load_scene("paper_silicone")
    assert literal.integrator.method == "rk45" and literal.asteroid.body == "bennu-radar"
    assert (literal.asteroid, literal.initial, literal.simulation) == (silicone.asteroid, silicone.initial,
                                                                      silicone.simulation)
    assert literal.probe.material == silicone.probe.material == "silicone_rubber"


def test_missing_scene_file():
    with pytest.raises(ConfigError, match="scene file not found: nowhere.yaml"):
        load_scene("nowhere.yaml")


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("probe:\n  young_modulus: 0\n", r"probe.young_modulus=0: must be a finite number > 0"),
        ("probe:\n  young_modulus: -1.0e6\n", r"probe.young_modulus=-1000000.0: must be a finite number > 0"),
        ("probe:\n  poisson_ratio: 0.5\n", r"probe.poisson_ratio=0.5: must be in \(-1, 0.5\)"),
        ("probe:\n  poisson_ratio: -1.2\n", r"probe.poisson_ratio=-1.2: must be in \(-1, 0.5\)"),
        ("probe:\n  thickness: 0.0\n", r"probe.thickness=0.0: must be a finite number > 0"),
        ("probe:\n  material: wood\n", r"probe.material='wood': must be one of"),
        ("probe:\n  blocks: glued\n", r"probe.blocks='glued': must be one of \['rigid', 'shell'\]"),
        ("contact:\n  friction: -0.1\n", r"contact.friction=-0.1: must be >= 0"),
        ("initial:\n  position: [0, 0]\n", r"initial.position=\[0, 0\]: must be a list of 3 finite numbers"),
        ("initial:\n  attitude: [1, 1, 0, 0]\n", r"initial.attitude=\[1, 1, 0, 0\]: must be a unit quaternion"),
        ("integrator:\n  method: euler\n", r"integrator.method='euler': must be one of"),
        ("simulation:\n  duration: -5\n", r"simulation.duration=-5: must be a finite number > 0"),
    ],
)
def test_bad_probe_contact_and_run_sections_fail_at_load(tmp_path, text, message):
    with pytest.raises(ConfigError, match=message):
        load_scene(write(tmp_path, text))


@pytest.mark.parametrize("field", ["simulation.duration", "asteroid.rotation_period", "contact.restitution",
                                   "probe.material", "initial.position", "integrator.safety", "asteroid.surface.degree"])
def test_booleans_are_refused_where_numbers_are_expected(field):
    value = [True, 0.0, 1.0] if field == "initial.position" else True
    with pytest.raises(ConfigError, match=rf"{field}=.*True.*: must be"):
        load_scene(None, {field: value})


def test_every_error_of_a_file_is_reported_at_once(tmp_path):
    text = ("astroid: {}\nprobe:\n  matrial: steel\n  thickness: -1\nsimulation:\n  duration: true\n"
            "  rest_speed: -1\n")
    with pytest.raises(ConfigError) as error:
        load_scene(write(tmp_path, text))
    message = str(error.value)
    assert "5 errors" in message and "\n" not in message
    for part in ("'astroid' (did you mean 'asteroid'?)", "'matrial' (did you mean 'material'?)", "probe.thickness=-1",
                 "simulation.duration=True", "simulation.rest_speed=-1"):
        assert part in message, part


def test_builtin_configs_load_by_name_and_a_near_miss_is_named():
    assert load_scene("paper_silicone") == load_scene("paper_silicone.yaml")
    assert load_scene("paper_steel").probe.material == "steel"
    with pytest.raises(ConfigError, match="scene file not found: paper_silicon; did you mean paper_silicone"):
        load_scene("paper_silicon")


def test_the_schema_names_the_materials_table_presets():
    from flexland_env.config import MATERIAL_PRESETS
    from flexland_env.probe.materials import PRESETS

    assert sorted(MATERIAL_PRESETS) == sorted(PRESETS)


def test_the_schema_does_not_import_model_code():
    import subprocess
    import sys

    code = ("import sys, flexland_env.config; "
            "print(sorted(m for m in sys.modules if m.startswith('flexland_env.probe')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out

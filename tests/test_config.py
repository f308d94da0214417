"""The typed config mirrors the Rust presets field for field."""

import dataclasses

from pead import PeadConfig, _native


def test_dataclass_defaults_are_the_rust_paper_preset():
    assert PeadConfig().to_dict() == _native.preset_config("paper")


def test_dataclass_covers_every_rust_field():
    assert sorted(PeadConfig().to_dict()) == sorted(_native.config_keys())


def test_every_field_has_a_docstring_with_units_or_meaning():
    import inspect

    import pead.config as cfg

    for section in (cfg.Geometry, cfg.Physics, cfg.Init, cfg.Compliance, cfg.Planner, cfg.Reward, cfg.Episode):
        src = inspect.getsource(section)
        for f in dataclasses.fields(section):
            after = src.split(f"    {f.name}:", 1)[1].split("\n", 2)[1]
            assert after.strip().startswith('"""'), f"{section.__name__}.{f.name} has no docstring"


def test_hard_preset_round_trips_and_nested_overrides_apply():
    hard = PeadConfig.preset("hard")
    assert hard.physics.friction == 0.5
    c = PeadConfig.from_dict({"physics": {"friction": 0.1}, "episode.max_steps": 60}, hard)
    assert c.physics.friction == 0.1 and c.episode.max_steps == 60
    assert c.init.position_error_mm == hard.init.position_error_mm
    assert hard.physics.friction == 0.5, "from_dict must not mutate its base"

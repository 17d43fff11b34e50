"""tribosim validate: schema, FMU parameters and variable maps are checked before any run."""

import pytest

from cosim.cli import main


@pytest.mark.parametrize("path", ["scenarios/reference.toml", "scenarios/glass.toml",
                                  "scenarios/paper_batch.toml", "scenarios/laws_batch.toml",
                                  "scenarios/swap_batch.toml",
                                  "scenarios/laws/glass_energy_dissipation.toml"])
def test_shipped_files_are_valid(path, capsys):
    assert main(["validate", path]) == 0
    assert "valid" in capsys.readouterr().out


@pytest.mark.parametrize("override, expected", [
    ('wear.base.variable_map={p="pressure"}', ["wear.base", "has no variable 'pressure'", "'p'"]),
    ("wear.slider.parameters.k_wearr=0.1", ["wear.slider", "has no parameter 'k_wearr'"]),
    ("wear.glass.parameters.H_fixed=-1.0", ["wear.glass", "H_fixed = -1"]),
    ('wear.base.fmu="missing.fmu"', ["wear.base.fmu", "missing.fmu", "no such FMU file"]),
])
def test_fmu_problems_are_named_before_running(override, expected, capsys):
    code = main(["validate", "scenarios/glass.toml", "--set", override])
    err = capsys.readouterr().err
    assert code == 2
    for text in expected:
        assert text in err, (text, err)

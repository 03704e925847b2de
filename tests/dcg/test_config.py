import pytest

from dcg.config import Choice, Open, load_config
from dcg.errors import ConfigError

SCHEMA = {"seed": 0, "model": {"kind": Choice("loglinear", ("loglinear", "neural")), "C": 1.0,
                               "max_iter": 100},
          "features": {"groups": Open({"words": True}, value=True)}, "output_dir": "runs/x",
          "tags": []}


def test_defaults_base_and_overrides(tmp_path):
    (tmp_path / "base.yaml").write_text("model: {C: 2}\nseed: 3\n")
    (tmp_path / "child.yaml").write_text("base: base.yaml\nmodel: {max_iter: 5}\n")
    cfg = load_config(tmp_path / "child.yaml", SCHEMA, ["model.kind=neural", "features.groups.geometry=false"])
    assert cfg["model"] == {"kind": "neural", "C": 2.0, "max_iter": 5}
    assert cfg["seed"] == 3 and cfg["output_dir"] == "runs/x"
    assert cfg["features"]["groups"] == {"words": True, "geometry": False}


@pytest.mark.parametrize("text,overrides,pattern", [
    ("modle: {C: 1}\n", [], r"unknown key 'modle'; did you mean 'model'"),
    ("model: {c: 1}\n", [], r"unknown key 'model.c'; did you mean 'model.C'"),
    ("model: {C: high}\n", [], r"model.C: must be a number"),
    ("model: {max_iter: 1.5}\n", [], r"model.max_iter: must be an integer"),
    ("model: {kind: svm}\n", [], r"model.kind: 'svm' is not one of"),
    ("features: {groups: {words: maybe}}\n", [], r"features.groups.words: must be a boolean"),
    ("", ["seed"], r"must look like key.path=value"),
    ("", ["model.C=x"], r"with --set overrides.*model.C: must be a number"),
    ("- a\n", [], r"must be a mapping"),
    ("model: {C: [1\n", [], r"not valid YAML"),
])
def test_bad_configs_name_the_key(tmp_path, text, overrides, pattern):
    p = tmp_path / "c.yaml"
    p.write_text(text)
    with pytest.raises(ConfigError, match=pattern):
        load_config(p, SCHEMA, overrides)


def test_base_cycle(tmp_path):
    (tmp_path / "a.yaml").write_text("base: b.yaml\n")
    (tmp_path / "b.yaml").write_text("base: a.yaml\n")
    with pytest.raises(ConfigError, match="cycle"):
        load_config(tmp_path / "a.yaml", SCHEMA)


def test_exponent_numbers_read_as_numbers_in_files_and_overrides():
    # PyYAML alone (YAML 1.1) reads "1e-4" as a string; a user writes it as a number
    from dcg.config import parse_override
    from dcg.readers import load_yaml

    assert load_yaml("tol: 1e-4\nC: 1e3\nname: '1e-4'") == {"tol": 1e-4, "C": 1000.0, "name": "1e-4"}
    assert parse_override("model.tol=1e-4") == (["model", "tol"], 1e-4)

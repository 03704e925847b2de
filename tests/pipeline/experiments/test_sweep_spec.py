"""Sweep files: expansion into variants and trials, overrides, and errors that name file and key."""

from __future__ import annotations

import pytest

from dcg.config import Choice, Open
from dcg.errors import ConfigError
from pipeline.experiments.spec import load_sweep, split_overrides

SCHEMA = {
    "seed": 0,
    "corpus": {"path": "data/corpus", "train_fraction": 1.0, "tag": ""},
    "model": {"kind": Choice("loglinear", ("loglinear", "neural")), "C": 1.0},
    "features": {"groups": Open({"words": True, "geometry": True}, value=True)},
    "inference": {"beam_width": 4},
    "evaluation": {"train_accuracy_limit": 2000},   # a top-level key the sweep file has too
}


def write(tmp_path, name, text):
    p = tmp_path / name
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)
    return p


@pytest.fixture
def base(tmp_path):
    return write(tmp_path, "default.yaml", "model: {C: 2.0}\n")


def test_grid_is_a_cartesian_product_and_seeds_repeat_it(tmp_path, base):
    p = write(tmp_path, "sweeps/g.yaml", """
base_config: ../default.yaml
grid: {model.C: [0.1, 1.0], inference.beam_width: [1, 8]}
seeds: [0, 1]
evaluation: {method: cv, folds: 3}
metrics: [root_accuracy]
""")
    spec = load_sweep(p, SCHEMA)
    assert spec.name == "g" and str(spec.output_dir) == "runs/sweeps/g"
    assert [v.name for v in spec.variants] == [
        "C=0.1,beam_width=1", "C=0.1,beam_width=8",
        "C=1.0,beam_width=1", "C=1.0,beam_width=8"]
    assert spec.variants[1].config["model"]["C"] == 0.1
    assert spec.variants[1].config["inference"]["beam_width"] == 8
    trials = spec.trials()
    assert len(trials) == 8
    assert [t.config["seed"] for t in trials[:2]] == [0, 1]
    assert len({t.id for t in trials}) == 8
    # ids are a pure function of config + seed + evaluation
    assert [t.id for t in load_sweep(p, SCHEMA).trials()] == [t.id for t in trials]
    assert spec.evaluation.folds == 3 and spec.evaluation.method == "cv"


def test_variations_named_overrides_and_product_with_grid(tmp_path, base):
    p = write(tmp_path, "v.yaml", """
base_config: default.yaml
variations:
  - {name: all}
  - {name: no-words, features.groups.words: false}
  - name: no-geometry
    features: {groups: {geometry: false}}
grid: {model.C: [1.0]}
""")
    spec = load_sweep(p, SCHEMA)
    names = [v.name for v in spec.variants]
    assert names == ["all,C=1.0", "no-words,C=1.0", "no-geometry,C=1.0"]
    assert spec.variants[0].config["features"]["groups"] == {"words": True, "geometry": True}
    assert spec.variants[1].config["features"]["groups"] == {"words": False, "geometry": True}
    assert spec.variants[2].config["features"]["groups"] == {"words": True, "geometry": False}
    assert spec.variants[0].config["model"]["C"] == 1.0  # grid wins over base_config


def test_set_overrides_route_to_sweep_or_training_config(tmp_path, base):
    p = write(tmp_path, "s.yaml", "base_config: default.yaml\ngrid: {model.C: [0.5, 1.0]}\nseeds: [0, 1, 2]\n")
    sweep_sets, train_sets = split_overrides(
        ["seeds=[7]", "trial.corpus.tag=paper", "evaluation.folds=2",
         "trial.evaluation.train_accuracy_limit=5", "train.model.C=4.0"], SCHEMA)
    assert sweep_sets == ["seeds=[7]", "evaluation.folds=2"]
    assert train_sets == [("corpus.tag", "paper"), ("evaluation.train_accuracy_limit", 5), ("model.C", 4.0)]
    spec = load_sweep(p, SCHEMA, ["seeds=[7]", "trial.corpus.tag=paper", "evaluation.folds=2",
                                  "trial.evaluation.train_accuracy_limit=5", "grid.model.C=[3.0]",
                                  "output_dir=" + str(tmp_path / "out")])
    assert spec.seeds == [7] and spec.evaluation.folds == 2
    assert [v.name for v in spec.variants] == ["C=3.0"]
    assert spec.variants[0].config["corpus"]["tag"] == "paper"
    assert spec.variants[0].config["evaluation"]["train_accuracy_limit"] == 5
    assert spec.trials()[0].config["seed"] == 7     # the trial's seed, not the config's
    assert spec.output_dir == tmp_path / "out"


@pytest.mark.parametrize("override", ["seed=3", "trial.seed=3"])
def test_set_seed_names_the_trials_with_that_seed(tmp_path, base, override):
    p = write(tmp_path, "s.yaml", "base_config: default.yaml\ngrid: {model.C: [0.5, 1.0]}\n")
    trials = load_sweep(p, SCHEMA, [override]).trials()
    assert [t.name for t in trials] == ["C=0.5/seed=3", "C=1.0/seed=3"]
    assert [t.seed for t in trials] == [3, 3] and [t.config["seed"] for t in trials] == [3, 3]
    with pytest.raises(ConfigError, match=r"seed must be an integer.*--set seeds=\[0,1,2\]"):
        load_sweep(p, SCHEMA, ["seed=[1, 2]"])


@pytest.mark.parametrize("override,pattern", [
    # a training key in the sweep file's form, and a sweep key in the trials' form: both forms named
    ("corpus.tag=paper", r"--set corpus.tag=paper: 'corpus.tag' is a key of the trials' training config, "
                         r"not of the sweep file; write --set trial.corpus.tag=paper"),
    ("evaluation.train_accuracy_limit=5", r"write --set trial.evaluation.train_accuracy_limit=5"),
    ("trial.seeds=[1]", r"'seeds' is a key of the sweep file, not of the trials' training config; "
                        r"write --set seeds=\[1\]"),
    ("trial.evaluation.folds=2", r"'evaluation.folds' is a key of the sweep file.*write --set evaluation.folds=2"),
    ("trial.grid.model.C=[1]", r"'grid.model.C' is a key of the sweep file"),
    ("seedz=1", r"'seedz' is a key of neither the sweep file nor the trials' training config; "
                r"did you mean 'seed'"),
])
def test_set_in_the_other_files_form_names_the_key_and_both_forms(tmp_path, base, override, pattern):
    p = write(tmp_path, "s.yaml", "base_config: default.yaml\n")
    with pytest.raises(ConfigError, match=pattern) as e:
        load_sweep(p, SCHEMA, [override])
    assert "--set KEY=VALUE" in str(e.value) or "--set trial." in str(e.value)


def test_set_output_dir_says_which_file_it_changes(tmp_path, base):
    p = write(tmp_path, "s.yaml", "base_config: default.yaml\noutput_dir: sweep-out\n")
    schema = {**SCHEMA, "output_dir": "runs/models/default"}
    spec = load_sweep(p, schema, [f"output_dir={tmp_path / 'report'}"])
    assert spec.output_dir == tmp_path / "report"
    assert spec.variants[0].config["output_dir"] == "runs/models/default"
    assert spec.notes == (f"--set output_dir={tmp_path / 'report'}: the sweep file's output_dir (where the "
                          "report is written); the trials' training config has it too: "
                          "--set trial.output_dir=...",)
    spec = load_sweep(p, schema, ["trial.output_dir=models-x"])
    assert str(spec.output_dir) == "sweep-out" and spec.variants[0].config["output_dir"] == "models-x"
    assert "the trials' training config output_dir" in spec.notes[0]
    assert load_sweep(p, schema, ["seeds=[1]"]).notes == ()


def test_sweep_base_inheritance_resolves_base_config_where_it_is_written(tmp_path, base):
    write(tmp_path, "sweeps/parent.yaml", "base_config: ../default.yaml\ngrid: {model.C: [1, 2]}\n")
    child = write(tmp_path, "elsewhere/child.yaml", "base: ../sweeps/parent.yaml\nseeds: [3]\n")
    spec = load_sweep(child, SCHEMA)
    assert spec.base_config == base.resolve()
    assert spec.base["model"]["C"] == 2.0 and spec.seeds == [3] and len(spec.variants) == 2


@pytest.mark.parametrize("text,pattern", [
    ("base_config: default.yaml\ngird: {model.C: [1]}\n", r"s\.yaml: unknown key 'gird'; did you mean 'grid'"),
    ("grid: {model.C: [1]}\n", r"s\.yaml: base_config: missing"),
    ("base_config: nope.yaml\n", r"nope\.yaml: cannot read config file: not found"),
    ("base_config: default.yaml\ngrid: {model.c: [1]}\n",
     r"s\.yaml: variant .c=1.: unknown key 'model.c'; did you mean 'model.C'"),
    ("base_config: default.yaml\ngrid: {model.C: 1}\n", r"s\.yaml: grid: model.C: must be a non-empty list"),
    ("base_config: default.yaml\ngrid: {model.C: []}\n", r"grid: model.C: must be a non-empty list"),
    ("base_config: default.yaml\ngrid: {model.C: [high]}\n", r"variant .C=high..*model.C: must be a number"),
    ("base_config: default.yaml\ngrid: {model.kind: [svm]}\n", r"model.kind: 'svm' is not one of"),
    ("base_config: default.yaml\nvariations: [{nmae: x}]\n",
     r"s\.yaml: variations\[0\]: needs a name.*did you mean 'name' instead of 'nmae'"),
    ("base_config: default.yaml\nvariations: [3]\n", r"variations\[0\]: must be a mapping"),
    ("base_config: default.yaml\nvariations: [{name: a}, {name: a}]\n", r"both named 'a'"),
    ("base_config: default.yaml\nevaluation: {method: holdout}\n", r"evaluation.method: 'holdout' is not one of"),
    ("base_config: default.yaml\nevaluation: {method: split, split: novel}\n", r"evaluation.split: 'novel'"),
    ("base_config: default.yaml\nevaluation: {folds: 1}\n", r"evaluation.folds: cross-validation needs at least 2"),
    ("base_config: default.yaml\nseeds: []\n", r"seeds: must be a non-empty list"),
    ("base_config: default.yaml\nseeds: [1, 1]\n", r"seeds: \[1, 1\] repeats a seed"),
    ("base_config: default.yaml\nmetrics: [1]\n", r"metrics: must be a list of metric names"),
    ("base_config: default.yaml\noverrides: {modle.C: 1}\n", r"unknown key 'modle'; did you mean 'model'"),
])
def test_bad_sweep_files_name_the_file_and_key(tmp_path, base, text, pattern):
    p = write(tmp_path, "s.yaml", text)
    with pytest.raises(ConfigError, match=pattern):
        load_sweep(p, SCHEMA)


def test_bad_set_override_names_the_key(tmp_path, base):
    p = write(tmp_path, "s.yaml", "base_config: default.yaml\n")
    with pytest.raises(ConfigError, match=r"inference.beam_widht.*did you mean 'inference.beam_width'"):
        load_sweep(p, SCHEMA, ["trial.inference.beam_widht=3"])
    with pytest.raises(ConfigError, match=r"with --set overrides.*seeds"):
        load_sweep(p, SCHEMA, ["seeds=3"])


def test_only_selects_variants(tmp_path, base):
    p = write(tmp_path, "s.yaml", "base_config: default.yaml\ngrid: {model.C: [0.5, 1.0, 2.0]}\n")
    spec = load_sweep(p, SCHEMA)
    spec.select(["C=2.0", "C=0.5"])
    assert [v.name for v in spec.variants] == ["C=0.5", "C=2.0"]
    with pytest.raises(ConfigError, match=r"no variant named 'C=1'; did you mean 'C=1.0'"):
        load_sweep(p, SCHEMA).select(["C=1"])


def test_range_check_runs_on_every_variant(tmp_path, base):
    def check(cfg, source):
        if cfg["model"]["C"] <= 0:
            raise ConfigError(f"{source}: model.C: must be positive")
        return cfg

    p = write(tmp_path, "s.yaml", "base_config: default.yaml\ngrid: {model.C: [1.0, 0.0]}\n")
    with pytest.raises(ConfigError, match=r"s\.yaml: variant 'C=0.0': model.C: must be positive"):
        load_sweep(p, SCHEMA, check=check)

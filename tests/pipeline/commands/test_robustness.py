"""Hostile inputs through the real entry points: a clear error (exit 2, the file, line or key
named), never a traceback, a hang or a silent acceptance (issue 21).

Readers' own limits are in test_robustness_readers.py, model directories and output paths in
test_robustness_models.py, random inputs in test_robustness_properties.py.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

from robustness_helpers import ROOT, WORLD, alias_bomb, assert_clean_error, nested_yaml, run_dcg, time_limit, write

pytestmark = pytest.mark.usefixtures("dcg_logs_in_tmp")


# --- worlds --------------------------------------------------------------------------------
def _world(tmp_path, text: str | bytes, name: str = "w.yaml"):
    return write(tmp_path / name, text)


def test_world_with_non_utf8_bytes_names_file_line_and_offset(tmp_path, capsys):
    bad = WORLD.encode().replace(b"laptop, in", b"lap\xff\xfetop, in")
    w = _world(tmp_path, bad)
    rc, _, err = run_dcg(["world", "show", w], capsys)
    assert_clean_error(rc, err, str(w), "not UTF-8", "offset", "line 7")


def test_world_with_deep_description_is_refused(tmp_path, capsys):
    w = _world(tmp_path, WORLD + f"description: {nested_yaml(500)}\n")
    rc, _, err = run_dcg(["world", "show", w], capsys)
    assert_clean_error(rc, err, str(w))
    assert "nest" in err


def test_world_description_must_be_text(tmp_path, capsys):
    w = _world(tmp_path, WORLD + "description: {a: [1, 2]}\n")
    rc, _, err = run_dcg(["world", "show", w], capsys)
    assert_clean_error(rc, err, str(w), "description", "string")


def test_object_in_two_places_is_refused(tmp_path, capsys):
    w = _world(tmp_path, WORLD.replace("type: laptop, in: jem", "type: laptop, in: [jem, harmony]"))
    rc, _, err = run_dcg(["world", "show", w], capsys)
    assert_clean_error(rc, err, str(w), "objects[3].in", "one place")


def test_in_given_twice_is_refused_with_both_lines(tmp_path, capsys):
    w = _world(tmp_path, WORLD + "  - id: drill\n    type: drill\n    in: jem\n    in: harmony\n")
    rc, _, err = run_dcg(["world", "show", w], capsys)
    assert_clean_error(rc, err, f"{w}:13", "'in' appears twice", "first at line 12")


@pytest.mark.parametrize("robot, found", [("laptop", "is a laptop, not a robot"),
                                          ("jem", "is a capsule, not a robot"),
                                          ("nobody", "unknown id 'nobody'")])
def test_robot_must_name_the_robot(tmp_path, capsys, robot, found):
    w = _world(tmp_path, WORLD.replace("robot: astrobee", f"robot: {robot}"))
    rc, _, err = run_dcg(["world", "show", w], capsys)
    assert_clean_error(rc, err, str(w), "robot", found)


def test_world_alias_bomb_is_refused_quickly(tmp_path, capsys):
    w = _world(tmp_path, WORLD + "junk:\n" + textwrap.indent(alias_bomb(), "  "))
    with time_limit(10):
        rc, _, err = run_dcg(["world", "show", w], capsys)
    assert_clean_error(rc, err, str(w), "aliases")


def test_world_too_large_is_refused_before_it_is_read(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("DCG_MAX_INPUT_BYTES", "100")
    w = _world(tmp_path, WORLD)
    rc, _, err = run_dcg(["world", "show", w], capsys)
    assert_clean_error(rc, err, str(w), "larger than the limit", "DCG_MAX_INPUT_BYTES")


def test_world_that_is_a_directory(tmp_path, capsys):
    (tmp_path / "d.yaml").mkdir()
    rc, _, err = run_dcg(["world", "show", tmp_path / "d.yaml"], capsys)
    assert_clean_error(rc, err, "d.yaml", "is a directory")


@pytest.mark.slow
def test_five_megabyte_world_loads_in_seconds(tmp_path):
    import time

    from dcg.world import load_world

    lines = ["name: big", "objects:"]
    lines += [f"  - {{id: cap{i}, type: capsule, position: [{i}.0, 0.0, 0.0]}}" for i in range(200)]
    lines.append("  - {id: astrobee, type: robot, in: cap0}")
    i, size = 0, sum(len(s) + 1 for s in lines)
    while size < 5_000_000:
        lines.append(f"  - {{id: obj{i}, type: tool, in: cap{i % 200}, names: [thing number {i}], "
                     f"position: [{i % 7}.5, {i % 11}.25, {i % 13}.125]}}")
        size += len(lines[-1]) + 1
        i += 1
    w = write(tmp_path / "big.yaml", "\n".join(lines) + "\n")
    started = time.process_time()
    world = load_world(w)
    assert len(world.objects) > 40_000
    assert time.process_time() - started < 20      # about 3 s of CPU measured; 160 s before


# --- corpora and meaning sets ----------------------------------------------------------------
def _line(**over) -> str:
    d = {"id": "x-1", "utterance": "go to the jem", "world": "tiny",
         "tree": "(VP {action(navigate,jem)} (VB go) (PP {object(jem)} (TO to) "
                 "(NP {object(jem)} (DT the) (NN jem))))"}
    d.update(over)
    return json.dumps(d)


def _corpus(tmp_path, *lines: str | bytes):
    root = tmp_path / "corpus"
    write(root / "worlds" / "tiny.yaml", WORLD)
    data = b"".join((ln if isinstance(ln, bytes) else ln.encode()) + b"\n" for ln in lines)
    write(root / "train.jsonl", data)
    return root


def test_valid_corpus_still_loads(tmp_path, capsys):
    root = _corpus(tmp_path, _line())
    rc, out, err = run_dcg(["corpus", "validate", root], capsys)
    assert rc == 0, err


@pytest.mark.parametrize("line, found", [
    (_line(world=5), "world: must be a world name"),
    (_line(world=None), "world: must be a world name"),
    (_line(world=["a"]), "world: must be a world name"),
    (_line(id=None), "id: must be a non-empty string"),
    (_line(id=""), "id: must be a non-empty string"),
    (_line(id=7), "id: must be a non-empty string"),
    (_line(utterance=3), "utterance: must be a string"),
    (_line(tree={"a": 1}), "tree: must be a string"),
    (_line(tags="paper"), "tags must be a list of strings"),
    ('{"id": "a", "id": "b", "utterance": "", "world": "tiny", "tree": ""}', "'id' appears twice"),
    ("[" * 5000 + "]" * 5000, "nests"),
    (_line(tree="(S " * 3000 + "(NN jem)" + ")" * 3000), "nests more than"),
    (_line(tree="(S {" + "a(" * 3000 + ")" * 3000 + "} (NN x))"), "nest more than"),
])
def test_bad_corpus_line_is_a_problem_with_file_and_line(tmp_path, capsys, line, found):
    root = _corpus(tmp_path, _line(id="ok-1"), line)
    rc, _, err = run_dcg(["corpus", "validate", root], capsys)
    assert_clean_error(rc, err, f"{root / 'train.jsonl'}:2", found, status=1)   # validate: exit 1
    rc, _, err = run_dcg(["corpus", "stats", root], capsys)
    assert_clean_error(rc, err, f"{root / 'train.jsonl'}:2", found)             # strict readers: exit 2


def test_corpus_with_non_utf8_bytes(tmp_path, capsys):
    root = _corpus(tmp_path, _line(), b'{"id": "\xc3\x28"}')
    rc, _, err = run_dcg(["corpus", "stats", root], capsys)
    assert_clean_error(rc, err, f"{root / 'train.jsonl'}:2", "not UTF-8", "offset")


@pytest.mark.parametrize("manifest, key", [("phrase_labels: 5", "phrase_labels"),
                                           ("pos_tags: [1, 2]", "pos_tags"),
                                           ("description: [a]", "description"),
                                           ("symbol_space: astrobee\nsymbol_space: observed", "appears twice")])
def test_bad_corpus_manifest(tmp_path, capsys, manifest, key):
    root = _corpus(tmp_path, _line())
    write(root / "corpus.yaml", manifest + "\n")
    rc, _, err = run_dcg(["corpus", "stats", root], capsys)
    assert_clean_error(rc, err, "corpus.yaml", key)


@pytest.mark.parametrize("field, value", [("id", None), ("world", 5), ("meaning", ["navigate", "jem"]),
                                          ("voice", 3)])
def test_bad_meaning_set_line(tmp_path, field, value):
    from dcg.errors import DCGError
    from dcg.meanings import load_meaning_set

    write(tmp_path / "worlds" / "tiny.yaml", WORLD)
    d = {"id": "m1", "utterance": "go to the jem", "world": "tiny", "meaning": "navigate jem", field: value}
    path = write(tmp_path / "free" / "set.jsonl", json.dumps(d) + "\n")
    with pytest.raises(DCGError, match=rf"set.jsonl:1: {field}: must be"):
        load_meaning_set(path)


# --- configs -----------------------------------------------------------------------------------
#: Out-of-range training settings, by the bound the message must state.
BAD_TRAIN_SETTINGS = {
    "> 0": ["model.tol=-1", "model.tol=0", "model.tol=.nan", "model.C=.inf", "model.positive_weight=-1",
            "corpus.train_fraction=0"],
    ">= 1": ["model.max_iter=0", "model.n_threads=-3", "inference.beam_width=0"],
    "< 1": ["inference.min_confidence=1.5"],
    "non-empty": ["mlflow.experiment=", "mlflow.experiment='  '", "output_dir="],
}


@pytest.mark.parametrize("override, found", [(override, found) for found, overrides in BAD_TRAIN_SETTINGS.items()
                                             for override in overrides])
def test_train_config_values_checked_before_fitting(capsys, override, found):
    key = override.partition("=")[0]     # the message names the key it refuses
    rc, _, err = run_dcg(["train", "--no-mlflow", "--set", override], capsys)
    assert_clean_error(rc, err, key, found)


@pytest.mark.parametrize("content, found", [
    (b"seed: 1\nmodel: {C: \xff}\n", "not UTF-8"),
    (b"model:\n  C: 1\n  C: 2\n", "'C' appears twice"),
    (alias_bomb().encode(), "aliases"),
    (b"model: &m {C: *m}\n", "recursive"),
    (("description: " + nested_yaml(300) + "\n").encode(), "nest"),
    (b"model: [unclosed\n", "not valid YAML"),
])
def test_bad_config_file(tmp_path, capsys, content, found):
    cfg = write(tmp_path / "c.yaml", content)
    with time_limit(10):
        rc, _, err = run_dcg(["train", cfg, "--no-mlflow"], capsys)
    assert_clean_error(rc, err, str(cfg), found)


def test_neural_config_values_checked(capsys):
    pytest.importorskip("torch")
    rc, _, err = run_dcg(["train", "--no-mlflow", "--set", "model.kind=neural",
                          "--set", "model.neural.lr=.inf"], capsys)
    assert_clean_error(rc, err, "model.neural.lr")


def test_model_tol_checked_by_the_model_too():
    from dcg.errors import ConfigError
    from dcg.model import LogLinearFactorModel

    for tol in (-1, 0, float("nan"), float("inf"), "x"):
        with pytest.raises(ConfigError, match="model.tol"):
            LogLinearFactorModel(tol=tol)


# --- fault configs and station files ---------------------------------------------------------
_SCENARIO = textwrap.dedent("""\
    model: {{dir: {model}, train_if_missing: false}}
    simulation: {{faults: {faults}}}
    scenarios:
      - {{name: a, world: paper_full, utterances: [go to the columbus capsule]}}
    """)


@pytest.mark.parametrize("faults, key", [
    ("{thruster_failure: 5}", "thruster_failure"),
    ("{thruster_failure: {scale: .nan}}", "thruster_failure.scale"),
    ("{thruster_failure: {scale: 0.5, start_s: .inf}}", "thruster_failure.start_s"),
    ("{thruster_failure: {scale: 0.5, force: 1}}", "thruster_failure"),
    ("{closed_hatches: [5]}", "closed_hatches[0]"),
    ("{closed_hatches: [[jem, jem]]}", "closed_hatches[0]"),
    ("{closed_hatches: 5}", "closed_hatches"),
    ("{position_noise_std_m: .nan}", "position_noise_std_m"),
    ("{position_noise_std_m: .inf}", "position_noise_std_m"),
    ("{position_noise_std_m: -1}", "position_noise_std_m"),
    ("{position_noise_std_m: [1]}", "position_noise_std_m"),
    ("{sensor_dropouts: [{start_s: 5, end_s: .nan}]}", "sensor_dropouts[0].end_s"),
    ("{sensor_dropouts: [7]}", "sensor_dropouts[0]"),
    ("{seed: 1.5}", "seed"),
    ("{wind: 3}", "wind"),
])
def test_bad_fault_config_refused_when_read(tmp_path, capsys, faults, key):
    cfg = write(tmp_path / "s.yaml", _SCENARIO.format(model=tmp_path / "no-model", faults=faults))
    rc, _, err = run_dcg(["scenario", cfg, "--no-mlflow"], capsys)
    assert_clean_error(rc, err, str(cfg), "simulation.faults", key)


def test_bad_fault_config_of_one_scenario(tmp_path, capsys):
    text = _SCENARIO.format(model=tmp_path / "no-model", faults="{}").replace(
        "utterances: [go to the columbus capsule]", "utterances: [go], faults: {closed_hatches: [[jem]]}")
    cfg = write(tmp_path / "s.yaml", text)
    rc, _, err = run_dcg(["scenario", cfg, "--no-mlflow"], capsys)
    assert_clean_error(rc, err, str(cfg), "scenarios[0].faults", "closed_hatches[0]")


def test_fault_scenario_types():
    from pipeline.sim.faults import FaultScenario, ScenarioError

    ok = FaultScenario.from_config({"closed_hatches": [["jem", "harmony"]], "position_noise_std_m": 0.1,
                                    "thruster_failure": {"scale": 0.5}, "seed": 3})
    assert ok.hatch_closed("harmony", "jem") and ok.thrust_scale(1.0) == 0.5
    for bad in ([1], "x", {"thruster_failure": True}, {"position_noise_std_m": True}):
        with pytest.raises(ScenarioError):
            FaultScenario.from_config(bad)


@pytest.mark.parametrize("station, found", [
    (b"capsules: \xff\n", "not UTF-8"),
    (b"capsules: [1, 2]\nhatches: []\n", "malformed"),
    (b"- 1\n- 2\n", "a station file is a mapping"),
    (b"name: a\nname: b\n", "appears twice"),
    (b"capsules: {a: {boxes: [[0, 0, 0, .nan, 1, 1]], centre: [0, 0, 0]}}\nhatches: []\n"
     b"dock: {position: [0, 0, 0], start: [0, 0, 0], approach: [0, 0, 0]}\ncollision_radius: 0.1\n",
     "finite number"),
    (b"capsules: {}\nhatches: []\ndock: {position: [0, 0, 0], start: [0, 0, 0], approach: [0, 0, 0]}\n"
     b"collision_radius: -1\n", "collision_radius"),
])
def test_bad_station_file(tmp_path, capsys, station, found):
    s = write(tmp_path / "station.yaml", station)
    w = _world(tmp_path, WORLD + f"station: {s}\n")
    rc, _, err = run_dcg(["world", "show", w, "--plot", tmp_path / "p.png"], capsys)
    assert_clean_error(rc, err, str(s), found)
    assert not (tmp_path / "p.png").exists()


# --- GR(1) spec files --------------------------------------------------------------------------
def _spec(tmp_path, text: str | bytes, name: str = "s.structuredslugs"):
    return write(tmp_path / name, text)


def test_negative_integer_range_synthesises_without_hanging(tmp_path, capsys):
    spec = _spec(tmp_path, "[INPUT]\na\n\n[OUTPUT]\nx:-5...3\n\n[SYS_INIT]\nx = 0\n\n"
                           "[SYS_TRANS]\nx' + 5 >= 2\n\n[SYS_LIVENESS]\nx = 3\n")
    rc, _, err = run_dcg(["synth", spec], capsys, seconds=20)
    assert rc == 0 and "realizable" in err, err


def test_negative_minimum_compiles_to_the_right_comparisons():
    import itertools
    import operator

    from pipeline.synthesis.formula import parse_prefix, truth_value
    from pipeline.synthesis.structured import parse_structuredslugs

    ops = {"<": operator.lt, "<=": operator.le, ">": operator.gt, ">=": operator.ge,
           "=": operator.eq, "!=": operator.ne}
    for (lhs, const), op in itertools.product([("x", 0), ("x + 3", 1), ("x + 2", 7)], ops):
        text = f"[OUTPUT]\nx:-5...3\ny:-2...6\n[SYS_TRANS]\n{lhs} {op} y + {const}\n"
        spec = parse_structuredslugs(text)
        formula = parse_prefix(spec.sys_trans[0])
        bits = {iv.name: iv for iv in spec.integers}
        for x, y in itertools.product(range(-5, 4), range(-2, 7)):
            values = {b: bool(((v - bits[n].minimum) >> k) & 1)
                      for n, v in (("x", x), ("y", y)) for k, b in enumerate(bits[n].bits)}
            left = x + (3 if "+ 3" in lhs else 2 if "+ 2" in lhs else 0)
            assert truth_value(formula, values) == ops[op](left, y + const), (lhs, op, x, y)


@pytest.mark.parametrize("body, found", [
    ("[OUTPUT]\nx:0...99999999999999\n", "32-bit limit"),
    ("[OUTPUT]\nx:5...3\n", "exceeds maximum"),
    ("[OUTPUT]\n:0...3\n", "no name"),
    ("[OUTPUT]\nb\n[SYS_TRANS]\n" + "(" * 2000 + "b" + ")" * 2000 + "\n", "nests"),
    ("[OUTPUT]\nb\n[SYS_TRANS]\n" + "!" * 5000 + "b\n", "nests"),
    ("[OUTPUT]\nb\n[SYS_TRANS]\n" + " <-> ".join(["b"] * 40) + "\n", "tokens"),
    ("[OUTPUT]\nb\n[SYS_TRANS]\n" + " -> ".join(["b"] * 3000) + "\n", "split it"),
    ("[OUTPUT]\nx:0...3\n[SYS_TRANS]\n" + " + ".join(["x"] * 3000) + " = 1\n", "split it"),
])
def test_bad_structured_spec_names_the_line(tmp_path, capsys, body, found):
    spec = _spec(tmp_path, body)
    rc, _, err = run_dcg(["synth", spec], capsys, seconds=20)
    assert_clean_error(rc, err, f"{spec}:", found)


@pytest.mark.parametrize("name", ["s.slugsin", "s.structuredslugs"])
def test_spec_with_non_utf8_bytes(tmp_path, capsys, name):
    spec = _spec(tmp_path, b"[INPUT]\na\n[OUTPUT]\n\xe9t\xe9\n", name)
    rc, _, err = run_dcg(["synth", spec], capsys)
    assert_clean_error(rc, err, f"{spec}:4", "not UTF-8")


# --- trees on the command line -------------------------------------------------------------------
def test_ground_deep_tree_is_refused(tiny_model, capsys):
    tree = "(S " * 5000 + "(NN jem)" + ")" * 5000
    rc, _, err = run_dcg(["ground", "--model", tiny_model, "--world", "paper_full", "--tree", tree], capsys)
    assert_clean_error(rc, err, "nests more than 100 phrases")


# --- the last-resort handler -------------------------------------------------------------------
def test_unexpected_exception_is_one_line_and_a_log(tmp_path, capsys, monkeypatch):
    from pipeline.commands import world as world_command

    def broken(args):
        raise TypeError("unhashable type: 'list'")

    monkeypatch.setenv("DCG_LOG_DIR", str(tmp_path / "logs"))
    monkeypatch.setattr(world_command, "run_show", broken)
    rc, _, err = run_dcg(["world", "show", "paper_full"], capsys)
    assert rc == 2 and "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "dcg world show failed unexpectedly: TypeError: unhashable type" in lines[0]
    assert "test_robustness.py" in lines[0]                 # where it happened
    logs = list((tmp_path / "logs").glob("dcg-*.log"))
    assert len(logs) == 1 and str(logs[0]) in lines[0]
    text = logs[0].read_text()
    assert "Traceback (most recent call last)" in text and "command: dcg world show paper_full" in text


def test_unexpected_oserror_names_its_file(tmp_path, capsys, monkeypatch):
    from pipeline.commands import world as world_command

    def broken(args):
        raise PermissionError(13, "Permission denied", "/some/file.yaml")

    monkeypatch.setenv("DCG_LOG_DIR", str(tmp_path))
    monkeypatch.setattr(world_command, "run_show", broken)
    rc, _, err = run_dcg(["world", "show", "paper_full"], capsys)
    assert rc == 2 and "file /some/file.yaml" in err and "Traceback" not in err


# --- a few real processes --------------------------------------------------------------------------
def _dcg(*argv, env=None, timeout=60):
    import os

    return subprocess.run([sys.executable, "-m", "pipeline.cli", *map(str, argv)], cwd=ROOT,
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, **(env or {})})


def test_subprocess_hostile_inputs(tmp_path):
    w = _world(tmp_path, WORLD.encode().replace(b"name: tiny", b"name: t\xffny"))
    spec = _spec(tmp_path, "[OUTPUT]\nx:-5...3\n[SYS_LIVENESS]\nx = 3\n")
    cfg = write(tmp_path / "bomb.yaml", alias_bomb())
    results = [_dcg("world", "show", w), _dcg("synth", spec, timeout=30), _dcg("train", cfg, "--no-mlflow"),
               _dcg("train", "--no-mlflow", "--set", "model.tol=-1"),
               _dcg("corpus", "synth", "--n", "2", "-o", tmp_path)]
    assert [r.returncode for r in results] == [2, 0, 2, 2, 2], [r.stderr for r in results]
    for r in results:
        assert "Traceback" not in r.stderr, r.stderr
    assert "not UTF-8" in results[0].stderr and "realizable" in results[1].stderr
    assert "aliases" in results[2].stderr and "model.tol" in results[3].stderr
    assert "is a directory" in results[4].stderr


def test_subprocess_last_resort_writes_a_log(tmp_path):
    code = ("import sys; from pipeline import cli; from pipeline.commands import world\n"
            "world.run_show = lambda args: {}[['x']]\n"
            "sys.exit(cli.main(['world', 'show', 'paper_full']))\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=60,
                       env={**__import__("os").environ, "DCG_LOG_DIR": str(tmp_path)})
    assert r.returncode == 2 and "Traceback" not in r.stderr and "failed unexpectedly" in r.stderr
    assert list(tmp_path.glob("dcg-*.log"))

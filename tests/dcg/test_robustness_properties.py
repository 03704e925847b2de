"""Random hostile inputs (hypothesis): every reader either accepts or raises a DCGError subclass
naming the file; never another exception, never a hang (each example is time-bounded)."""

from __future__ import annotations

import importlib
import json
import string

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dcg.errors import DCGError
from robustness_helpers import WORLD, time_limit

SETTINGS = settings(max_examples=60, deadline=None, derandomize=True,
                    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
#: Bytes that look like what the readers meet: structure characters, UTF-8 and broken UTF-8.
NOISE = st.one_of(
    st.binary(max_size=300),
    st.text(alphabet=string.printable + "éü\u2028\x00", max_size=300).map(lambda s: s.encode("utf-8")),
    st.lists(st.sampled_from([b"[", b"]", b"{", b"}", b":", b"- ", b"\n", b"  ", b"&a ", b"*a", b"x",
                              b"1", b"'", b'"', b"\xff", b"\xc3", b"<<: ", b"!!python/object "]),
             max_size=200).map(b"".join),
)


def _accepts_or_names(read, source, named: str, error: type[Exception] = DCGError) -> None:
    """``read(source)`` accepts it or raises ``error`` with ``named`` (the file) in the message, within 10 s."""
    with time_limit(10):
        try:
            read(source)
        except error as e:
            assert named in str(e), str(e)


#: Each reader of a whole file, by module, function and the file name it is given (the suffix picks
#: the spec format); imported in the test, so collecting stays quick.
FILE_READERS = {
    "world": ("dcg.world", "load_world", "w.yaml"),
    "config": ("train.config", "load_train_config", "c.yaml"),
    "slugsin spec": ("pipeline.synthesis.spec", "load_spec", "s.slugsin"),
    "structured spec": ("pipeline.synthesis.spec", "load_spec", "s.structuredslugs"),
}


@pytest.mark.parametrize("reader", FILE_READERS)
@SETTINGS
@given(data=NOISE)
def test_random_bytes_as_a_file(tmp_path_factory, reader, data):
    module, function, name = FILE_READERS[reader]
    path = tmp_path_factory.mktemp("r") / name
    path.write_bytes(data)
    _accepts_or_names(getattr(importlib.import_module(module), function), path, path.name)


@SETTINGS
@given(data=NOISE, where=st.integers(0, len(WORLD)))
def test_random_bytes_inside_a_valid_world(tmp_path_factory, data, where):
    from dcg.world import load_world

    path = tmp_path_factory.mktemp("w") / "w.yaml"
    raw = WORLD.encode()
    path.write_bytes(raw[:where] + data + raw[where:])
    _accepts_or_names(load_world, path, path.name)


@SETTINGS
@given(lines=st.lists(NOISE, max_size=4))
def test_random_bytes_as_a_corpus(tmp_path_factory, lines):
    from dcg.corpus import validate_corpus

    root = tmp_path_factory.mktemp("corpus")
    (root / "train.jsonl").write_bytes(b"\n".join(lines))
    with time_limit(10):
        corpus, problems = validate_corpus(root)     # problems are listed, never raised
    assert all(str(root / "train.jsonl") in str(p) for p in problems)


@SETTINGS
@given(value=st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
                          lambda kids: st.lists(kids, max_size=3) | st.dictionaries(st.text(max_size=5), kids,
                                                                                    max_size=3),
                          max_leaves=30),
       key=st.sampled_from(["id", "utterance", "world", "tree", "tags", "note"]))
def test_random_json_values_in_a_corpus_line(tmp_path_factory, value, key):
    from dcg.corpus import validate_corpus

    root = tmp_path_factory.mktemp("corpus")
    (root / "worlds").mkdir()
    (root / "worlds" / "tiny.yaml").write_text(WORLD)
    line = {"id": "a", "utterance": "go", "world": "tiny", "tree": "(VP {} (VB go))", key: value}
    (root / "train.jsonl").write_text(json.dumps(line) + "\n")
    with time_limit(10):
        validate_corpus(root)


_FORMULA_TOKENS = ["x", "y", "b", "b'", "x'", "0", "1", "5", "(", ")", "[", "]", "!", "&", "|", "^",
                   "->", "<->", "<", "<=", "=", "!=", ">", ">=", "+", "-", "*", "TRUE", "FALSE", "X", "next"]


@SETTINGS
@given(tokens=st.lists(st.sampled_from(_FORMULA_TOKENS), min_size=1, max_size=40),
       lo=st.integers(-20, 5), width=st.integers(0, 20))
def test_random_structured_formulas(tokens, lo, width):
    from pipeline.synthesis.structured import parse_structuredslugs

    text = (f"[INPUT]\nb\n[OUTPUT]\nx:{lo}...{lo + width}\ny:-3...4\n"
            f"[SYS_TRANS]\n{' '.join(tokens)}\n")
    _accepts_or_names(lambda t: parse_structuredslugs(t, "f.structuredslugs"), text, "f.structuredslugs:")


@SETTINGS
@given(shape=st.lists(st.sampled_from(["(", ")", "(S ", "(NN x)", "{}", "{object(jem)}", "{", "}", " ", "x"]),
                      max_size=300))
def test_random_trees(shape):
    from dcg.tree import parse_tree

    with time_limit(10):
        try:
            parse_tree("".join(shape))
        except DCGError:
            pass


@SETTINGS
@given(depth=st.integers(1, 3000), kind=st.sampled_from(["[", "{a: "]))
def test_random_nesting_depths(depth, kind):
    from dcg.readers import MAX_NESTING, InputFileError, load_json, load_yaml

    close = "]" if kind == "[" else "}"
    text = kind * depth + "1" + close * depth
    with time_limit(10):
        try:
            load_yaml(text, "n.yaml")
            assert depth <= MAX_NESTING
        except InputFileError as e:
            assert depth > MAX_NESTING and "n.yaml" in str(e)
        if kind == "[":
            try:
                load_json(text, "n.json")
                assert depth <= MAX_NESTING
            except InputFileError:
                assert depth > MAX_NESTING


@SETTINGS
@given(text=st.text(max_size=200))
def test_random_yaml_text(text):
    from dcg.readers import InputFileError, load_yaml

    _accepts_or_names(lambda t: load_yaml(t, "r.yaml"), text, "r.yaml", InputFileError)


@SETTINGS
@given(faults=st.dictionaries(
    st.sampled_from(["seed", "closed_hatches", "position_noise_std_m", "sensor_dropouts", "thruster_failure"]),
    st.recursive(st.none() | st.booleans() | st.integers() | st.floats() | st.text(max_size=5),
                 lambda kids: st.lists(kids, max_size=3) | st.dictionaries(
                     st.sampled_from(["scale", "start_s", "end_s", "x"]), kids, max_size=3), max_leaves=10),
    max_size=3))
def test_random_fault_configs(faults):
    import math

    from pipeline.sim.faults import FaultScenario

    try:
        scenario = FaultScenario.from_config(faults)
    except DCGError:
        return
    assert math.isfinite(scenario.position_noise_std_m) and scenario.position_noise_std_m >= 0
    assert scenario.thruster_failure is None or 0 < scenario.thruster_failure.scale <= 1


@pytest.mark.parametrize("seed", range(3))
def test_random_overrides_never_escape(seed):
    import random

    from train.config import load_train_config

    rng = random.Random(seed)
    keys = ["model.C", "model.tol", "model.max_iter", "inference.beam_width", "mlflow.experiment",
            "corpus.train_fraction", "output_dir", "seed", "model.kind"]
    values = ["", "-1", ".nan", ".inf", "0", "[1, 2]", "{a: 1}", "x", "1e400", "true", "null"]
    for _ in range(40):
        try:
            load_train_config(None, [f"{rng.choice(keys)}={rng.choice(values)}"])
        except DCGError:
            pass

"""dcg.readers: the one place files are read (sizes, encodings, YAML and JSON limits)."""

from __future__ import annotations

import gc

import pytest
import yaml

from dcg import readers
from dcg.errors import ConfigError
from dcg.readers import InputFileError, load_json, load_yaml, load_yaml_file, read_bytes, read_text
from robustness_helpers import alias_bomb, nested_yaml, time_limit, write


def test_the_c_loader_is_used_when_pyyaml_has_it():
    if getattr(yaml, "__with_libyaml__", False):
        assert readers.BaseYAMLLoader is yaml.CSafeLoader
    else:
        assert readers.BaseYAMLLoader is yaml.SafeLoader


def test_ordinary_yaml_features_still_work():
    text = "base: &b {x: 1, y: 2}\nover: {<<: *b, y: 3}\nlist: [*b, *b]\nempty:\n"
    data = load_yaml(text, "f.yaml")
    assert data["over"] == {"x": 1, "y": 3} and data["list"] == [{"x": 1, "y": 2}] * 2
    assert data["empty"] is None and load_yaml("", "f.yaml") is None


def test_duplicate_key_names_both_lines():
    with pytest.raises(InputFileError, match=r"f.yaml:3: key 'a' appears twice .*first at line 1"):
        load_yaml("a: 1\nb: 2\na: 3\n", "f.yaml")
    with pytest.raises(InputFileError, match="appears twice"):
        load_yaml("outer: {inner: {k: 1, k: 2}}", "f.yaml")


def test_alias_bomb_refused_without_expanding():
    with time_limit(5):
        with pytest.raises(InputFileError, match="aliases"):
            load_yaml(alias_bomb(), "bomb.yaml")


def test_recursive_alias_refused():
    with pytest.raises(InputFileError, match="recursive"):
        load_yaml("a: &a [1, *a]", "r.yaml")


@pytest.mark.parametrize("depth, ok", [(readers.MAX_NESTING - 1, True), (readers.MAX_NESTING + 1, False),
                                       (5000, False)])
def test_nesting_limit(depth, ok):
    text = nested_yaml(depth)
    if ok:
        assert load_yaml(text, "n.yaml")
        assert load_json(text, "n.json")
    else:
        with pytest.raises(InputFileError, match="nest"):
            load_yaml(text, "n.yaml")
        with pytest.raises(InputFileError, match="nest"):
            load_json(text, "n.json")


def test_block_style_nesting_limit():
    text = "".join("  " * i + f"k{i}:\n" for i in range(150)) + "  " * 150 + "v\n"
    with pytest.raises(InputFileError, match="nest"):
        load_yaml(text, "deep.yaml")


def test_utf8_errors_name_offset_line_and_column(tmp_path):
    p = write(tmp_path / "x.yaml", b"a: 1\nb: caf\xe9\n")
    with pytest.raises(ConfigError, match=r"x.yaml:2: .*byte 0xe9 at offset 11 \(line 2, column 7\)"):
        read_text(p, what="config", error=ConfigError)


def test_byte_order_mark_is_accepted(tmp_path):
    p = write(tmp_path / "bom.yaml", b"\xef\xbb\xbfa: 1\n")
    assert load_yaml_file(p) == {"a": 1}


def test_size_limit_and_its_variable(tmp_path, monkeypatch):
    p = write(tmp_path / "x.yaml", "a: 1\n" * 100)
    assert read_bytes(p)
    monkeypatch.setenv(readers.MAX_INPUT_ENV, "50")
    with pytest.raises(InputFileError, match="larger than the limit"):
        read_bytes(p)
    monkeypatch.setenv(readers.MAX_INPUT_ENV, "lots")
    with pytest.raises(InputFileError, match="whole number"):
        read_bytes(p)


def test_endless_device_is_cut_off():
    with time_limit(5):
        with pytest.raises(InputFileError, match="larger than the limit"):
            read_bytes("/dev/zero", limit=1000)


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(InputFileError, match="not found"):
        read_text(tmp_path / "missing.yaml")
    with pytest.raises(InputFileError, match="is a directory"):
        read_text(tmp_path)


def test_json_duplicates_and_line_numbers():
    with pytest.raises(InputFileError, match=r"c.jsonl:7: key 'id' appears twice"):
        load_json('{"id": 1, "id": 2}', "c.jsonl", line=7)
    with pytest.raises(InputFileError, match=r"c.jsonl:7: not valid JSON"):
        load_json('{"id": ', "c.jsonl", line=7)
    assert load_json('{"a": [1, {"b": null}]}', "ok.json") == {"a": [1, {"b": None}]}


def test_garbage_collector_state_is_restored():
    assert gc.isenabled()
    load_yaml("a: [1, 2]", "f.yaml")
    with pytest.raises(InputFileError):
        load_yaml("a: [1, 2", "f.yaml")
    assert gc.isenabled()
    gc.disable()
    try:
        load_yaml("a: 1", "f.yaml")
        assert not gc.isenabled()
    finally:
        gc.enable()


def test_override_values_use_the_same_reader():
    from dcg.config import parse_override

    assert parse_override("model.C=0.5") == (["model", "C"], 0.5)
    assert parse_override("a.b=[1, 2]") == (["a", "b"], [1, 2])
    assert parse_override("a=: not yaml [") == (["a"], ": not yaml [")     # kept as text
    assert parse_override("a={k: 1, k: 2}")[1] == "{k: 1, k: 2}"            # refused as YAML: text

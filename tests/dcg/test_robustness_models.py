"""Damaged model directories and impossible output paths: a clear error at once, exit 2 (issue 21)."""

from __future__ import annotations

import io
import json
import shutil
import zipfile

import numpy as np
import pytest

from robustness_helpers import assert_clean_error, rechecksum, run_dcg, write

pytestmark = pytest.mark.usefixtures("dcg_logs_in_tmp")


@pytest.fixture
def model(tiny_model, tmp_path):
    """A private copy of the tiny model to damage."""
    out = tmp_path / "model"
    shutil.copytree(tiny_model, out)
    return out


def _ground(model_dir, capsys):
    return run_dcg(["ground", "--model", model_dir, "--world", "paper_full", "go to the jem"], capsys)


def test_the_undamaged_copy_grounds(model, capsys):
    rc, out, err = run_dcg(["ground", "--model", model, "--world", "paper_full", "--tree",
                            "(VP (VB go) (PP (TO to) (NP (DT the) (NN jem))))"], capsys)
    assert rc == 0, err


def test_truncated_npz_behind_a_matching_checksum(model, capsys):
    data = (model / "weights.npz").read_bytes()
    (model / "weights.npz").write_bytes(data[: len(data) // 2])
    rechecksum(model)
    rc, _, err = _ground(model, capsys)
    assert_clean_error(rc, err, "weights.npz", "damaged", "retrain")


def test_truncated_npz_is_caught_by_its_checksum(model, capsys):
    data = (model / "features.npz").read_bytes()
    (model / "features.npz").write_bytes(data[:100])
    rc, _, err = _ground(model, capsys)
    assert_clean_error(rc, err, "features.npz", "checksum")


def _npy(shape, payload: bytes, descr: str = "<f8") -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": descr, "fortran_order": False, "shape": shape})
    return buf.getvalue() + payload


def test_npz_header_claiming_a_trillion_elements(model, capsys):
    with zipfile.ZipFile(model / "weights.npz", "w") as zf:
        zf.writestr("coef.npy", _npy((10**12,), b"\0" * 64))
        zf.writestr("intercept.npy", _npy((1,), b"\0" * 8))
    rechecksum(model)
    rc, _, err = _ground(model, capsys)
    assert_clean_error(rc, err, "weights.npz", "claims shape (1000000000000,)", "8,000,000,000,000 bytes")


def test_npz_with_an_object_array_is_never_unpickled(tmp_path):
    from dcg.errors import ModelError
    from dcg.readers import load_npz

    path = tmp_path / "x.npz"
    np.savez(path, a=np.array([{"evil": 1}], dtype=object))
    with pytest.raises(ModelError, match="Python objects"):
        load_npz(path, error=ModelError)


def test_npz_round_trip(tmp_path):
    from dcg.readers import load_npz

    path = tmp_path / "ok.npz"
    np.savez(path, a=np.arange(5), b=np.ones((2, 3), dtype=np.float32))
    arrays = load_npz(path)
    assert arrays["a"].tolist() == [0, 1, 2, 3, 4] and arrays["b"].shape == (2, 3)


def test_deeply_nested_parser_json(model, capsys):
    write(model / "parser" / "parser.json", "[" * 100_000 + "]" * 100_000)
    doc = json.loads((model / "model.json").read_text())
    doc["parser"] = True
    doc["checksums"]["parser/parser.json"] = ""
    (model / "model.json").write_text(json.dumps(doc))
    rechecksum(model)
    rc, _, err = _ground(model, capsys)
    assert_clean_error(rc, err, "parser.json", "nests")


@pytest.mark.parametrize("name, content, found", [
    ("model.json", b'{"format": "\xff"}', "not UTF-8"),
    ("model.json", b'{"format": 1, "format": 2}', "appears twice"),
    ("model.json", b"[" * 50_000, "nests"),
    ("factor.json", b"[1, 2]", "factor.json"),
    ("loglinear.json", b'{"C": 1, "tol": -1}', "model.tol"),
    ("loglinear.json", b'{"C": 1, "rm -rf": 1}', "loglinear.json"),
])
def test_damaged_model_json_files(model, capsys, name, content, found):
    (model / name).write_bytes(content)
    if name != "model.json":
        rechecksum(model)
    rc, _, err = _ground(model, capsys)
    assert_clean_error(rc, err, found)


def test_model_json_that_is_not_an_object(model, capsys):
    doc = json.loads((model / "model.json").read_text())
    doc["inference"] = ["not", "a", "mapping"]
    (model / "model.json").write_text(json.dumps(doc))
    rc, _, err = _ground(model, capsys)
    assert_clean_error(rc, err, "damaged or incompatible model")


# --- output paths ----------------------------------------------------------------------------------
@pytest.fixture
def blocker(tmp_path):
    """A plain file that other paths try to go through."""
    return write(tmp_path / "a_file", "x")


def test_output_file_options(tmp_path, blocker, capsys):
    spec = write(tmp_path / "s.slugsin", "[INPUT]\n[OUTPUT]\nb\n[SYS_LIVENESS]\nb\n")
    cases = [
        (["corpus", "synth", "--n", "2", "-o", tmp_path], "is a directory"),
        (["corpus", "synth", "--n", "2", "-o", blocker / "x.jsonl"], "is a file, not a folder"),
        (["synth", spec, "--explicit-strategy", "-o", tmp_path], "is a directory"),
        (["synth", spec, "--explicit-strategy", "-o", blocker / "deeper" / "s.json"], "is a file, not a folder"),
        (["corpus", "annotate", "--world", "iss", "--corpus", "data/corpus", "go", "-o", tmp_path],
         "is a directory"),
        (["world", "show", "paper_full", "--plot", tmp_path], "is a directory"),
        (["world", "show", "paper_full", "--plot", "/dev/null"], "not a regular file"),
        (["world", "show", "paper_full", "--plot", tmp_path / ("n" * 300 + ".png")], "long"),
    ]
    for argv, found in cases:
        rc, out, err = run_dcg(argv, capsys)
        assert_clean_error(rc, err, found)
        assert "argument" in err          # refused by the parser, before any work


def test_several_specs_check_every_output_first(tmp_path, capsys):
    spec = write(tmp_path / "s.slugsin", "[INPUT]\n[OUTPUT]\nb\n[SYS_LIVENESS]\nb\n")
    (tmp_path / "out.1").mkdir()
    rc, _, err = run_dcg(["synth", spec, spec, "--explicit-strategy", "-o", tmp_path / "out"], capsys)
    assert_clean_error(rc, err, "out.1", "is a directory")
    assert not (tmp_path / "out.0").exists()         # nothing written before the check


def test_output_directory_options(tmp_path, blocker, capsys):
    cases = [
        (["chat", "--model", "nowhere", "--world", "iss", "--run-dir", blocker], "is a file, not a directory"),
        (["corpus", "import-h2sl", tmp_path, blocker / "out"], "is a file, not a folder"),
        (["corpus", "export-h2sl", "data/corpus", blocker], "is a file, not a directory"),
    ]
    for argv, found in cases:
        rc, _, err = run_dcg(argv, capsys)
        assert_clean_error(rc, err, found, "argument")


def test_config_output_dirs_checked_before_the_work(tmp_path, blocker, capsys):
    scen = write(tmp_path / "s.yaml", "model: {dir: nowhere, train_if_missing: false}\n"
                                      "scenarios: [{name: a, world: paper_full, utterances: [go]}]\n")
    cases = [
        (["train", "--no-mlflow", "--set", f"output_dir={blocker}"], "output_dir"),
        (["train", "--no-mlflow", "--set", f"output_dir={blocker}/model"], "output_dir"),
        (["scenario", scen, "--no-mlflow", "--set", f"output_dir={blocker}/x"], "output_dir"),
        (["sweep", "configs/sweeps/regularisation.yaml", "--dry-run", "--set", f"output_dir={blocker}"],
         "output_dir"),
    ]
    for argv, found in cases:
        rc, _, err = run_dcg(argv, capsys)
        assert_clean_error(rc, err, found, str(blocker))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "dcg-logs", "s.yaml"] or \
        sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "s.yaml"]


def test_check_output_paths_directly(tmp_path):
    from dcg.readers import OutputPathError, check_output_dir, check_output_file

    assert check_output_file(tmp_path / "new" / "deeper" / "f.json") == tmp_path / "new" / "deeper" / "f.json"
    assert check_output_dir(tmp_path / "new" / "dir")
    write(tmp_path / "exists.json", "{}")
    assert check_output_file(tmp_path / "exists.json")
    for bad in ("", "   "):
        with pytest.raises(OutputPathError, match="empty"):
            check_output_file(bad)
        with pytest.raises(OutputPathError, match="empty"):
            check_output_dir(bad)
    with pytest.raises(OutputPathError, match="is a file"):
        check_output_dir(tmp_path / "exists.json")

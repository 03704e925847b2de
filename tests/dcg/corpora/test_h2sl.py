"""h2sl import and export: fixtures -> corpus -> validate -> XML -> corpus again."""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
import yaml

from dcg.corpus import SPACE_BUILDERS, load_corpus, validate_corpus
from dcg.errors import DCGError
from dcg.h2sl_space import generate_space, object_colors, scrape_dictionary
from dcg.symbols import Symbol, parse_symbol
from pipeline.cli import main
from dcg.corpora.h2sl import (MISMATCH_TAG, H2slError, export_h2sl, import_h2sl, read_h2sl_file,
                           symbol_from_xml, symbol_to_xml)

FIXTURES = Path(__file__).resolve().parents[2] / "fixtures" / "h2sl"


@pytest.fixture(scope="module")
def imported(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("h2sl") / "corpus"
    import_h2sl(FIXTURES, out)
    return out


@pytest.fixture(scope="module")
def corpus(imported):
    return load_corpus(imported)


def test_import_writes_a_valid_corpus(imported):
    corpus, problems = validate_corpus(imported)
    assert problems == []
    assert [e.id for e in corpus] == sorted(p.stem for p in FIXTURES.glob("*.xml"))
    assert corpus.symbol_space == "observed" and corpus.splits == ["all"]
    manifest = yaml.safe_load((imported / "corpus.yaml").read_text())
    assert manifest["symbol_space"] == "observed"
    assert (imported / "worlds").is_dir() and (imported / "h2sl.yaml").is_file()


def test_words_follow_the_instruction(corpus):
    ex = {e.id: e for e in corpus}
    # example_corpus writes order="0" everywhere and puts the CC before the conjuncts
    assert ex["ex_0004"].tree.to_string(False) == (
        "(VP (VB walk) (PP (TO to) (NP (NP (DT the) (NN chair)) (CC and) (NP (DT the) (NN crate)))))")
    assert ex["ex_0001"].tree.to_string() == (
        "(VP {constraint(constraint_type=inside,payload=o0,reference=o1,reference_relation=na)} "
        "(VB walk) (PP {object(o1)} (TO to) (NP {object(o1)} (DT the) (NN box))))")


def test_text_mismatch_is_tagged_and_kept(imported):
    lines = [json.loads(x) for x in (imported / "all.jsonl").read_text().splitlines()]
    grp = next(d for d in lines if d["id"] == "grp_0012")
    assert MISMATCH_TAG in grp["tags"] and grp["note"] == "the four white chairs to the robot's left"
    assert grp["utterance"] == "the four white chairs to the robot 's left"


def test_generic_symbols_nested_and_quoted(corpus):
    syms = {s for e in corpus for p in e.tree.postorder() for s in p.groundings}
    rc = [s for s in syms if s.cls == "region_container"]
    assert rc and isinstance(rc[0].args[0], Symbol) and rc[0].args[0].cls == "container"
    cont = next(s for s in syms if s.cls == "container")
    assert '"' in cont.text and "," in cont.get("object_ids")
    assert parse_symbol(cont.text) == cont
    assert {"object_property", "abstract_container", "region_abstract_container", "index",
            "number", "object_color", "container_type", "constraint"} <= {s.cls for s in syms}


def test_symbol_xml_round_trip():
    for xml in ['<constraint constraint_type="inside" payload="o0" reference="o1" reference_relation="na"/>',
                '<region spatial_relation_type="front" object_id="husky"/>',
                '<object id="o1"/>', '<index value="2"/>',
                '<region_container spatial_relation_type="front"><container container_type="group" '
                'object_ids="b,a"/></region_container>']:
        sym = symbol_from_xml(ET.fromstring(xml))
        again = symbol_from_xml(symbol_to_xml(sym))
        assert again == sym and parse_symbol(sym.text) == sym
    assert symbol_from_xml(ET.fromstring('<region spatial_relation_type="left" object_id="o2"/>')) \
        == Symbol.make("region", "left", "o2")
    # h2sl compares containers as sets: ids are sorted
    c = symbol_from_xml(ET.fromstring('<container container_type="row" object_ids="c2,c1"/>'))
    assert c.get("object_ids") == "c1,c2"
    # the legacy colour attribute is the same symbol
    assert symbol_from_xml(ET.fromstring('<object_color object_color="na"/>')) == \
        symbol_from_xml(ET.fromstring('<object_color object_color_type="na"/>'))
    with pytest.raises(H2slError, match="expected"):
        symbol_from_xml(ET.fromstring('<region spatial_relation_type="left"/>'), "f.xml")


def test_export_then_reimport_is_equal(imported, tmp_path):
    n = export_h2sl(imported, tmp_path / "xml")
    assert n == len(list(FIXTURES.glob("*.xml")))
    import_h2sl(tmp_path / "xml", tmp_path / "again")
    a, b = load_corpus(imported), load_corpus(tmp_path / "again")
    assert [(e.id, e.utterance, e.tree, e.tags[:1]) for e in a] == \
        [(e.id, e.utterance, e.tree, e.tags[:1]) for e in b]
    for ea, eb in zip(a, b):
        assert ea.world.objects == eb.world.objects
    sa = yaml.safe_load((imported / "h2sl.yaml").read_text())
    sb = yaml.safe_load((tmp_path / "again" / "h2sl.yaml").read_text())
    assert sa["dictionary"] == sb["dictionary"] and sa["worlds"] == sb["worlds"]
    # the exported XML keeps the instruction and the world's attributes
    x = ET.parse(tmp_path / "xml" / "grp_0012.xml").getroot()
    assert x.find("instruction").get("text") == "the four white chairs to the robot's left"
    orig = ET.parse(FIXTURES / "oig_0001.xml").getroot().find("world")
    back = ET.parse(tmp_path / "xml" / "oig_0001.xml").getroot().find("world")
    assert [o.attrib for o in orig] == [o.attrib for o in back]


def test_colours_and_robot(corpus):
    oig = next(e for e in corpus if e.id == "oig_0001")
    assert object_colors(oig.world)["cone0"] == "orange"
    man = next(e for e in corpus if e.id == "man_0015")
    assert man.world.robot is not None   # two robot hands: the first is named the robot


def test_space_is_built_from_world_and_dictionary_not_gold(corpus):
    ex = next(e for e in corpus if e.id == "ex_0002")
    space = corpus.space(ex.world)
    gold = {s for p in ex.tree.postorder() for s in p.groundings}
    assert gold <= set(space.symbols)
    # every object of the world is there, and regions/constraints over objects not in the gold
    assert {Symbol.make("object", o) for o in ex.world.ids} <= set(space.symbols)
    assert len(space) > 5 * len(gold)
    # a dictionary scraped from one example still yields symbols about every world object
    d = scrape_dictionary([(ex.world, ex.tree)])
    sp = generate_space(ex.world, d)
    regions = {s.args[1] for s in sp if s.cls == "region"}
    assert regions == set(ex.world.ids)


def test_observed_builder_is_registered():
    assert "observed" in SPACE_BUILDERS


def test_observed_space_needs_its_sidecar(tmp_path, imported):
    import shutil

    shutil.copytree(imported, tmp_path / "c")
    (tmp_path / "c" / "h2sl.yaml").unlink()
    with pytest.raises(DCGError, match="h2sl.yaml"):
        load_corpus(tmp_path / "c")


def test_cli_import_validate_export(tmp_path, capsys):
    assert main(["corpus", "import-h2sl", str(FIXTURES), str(tmp_path / "c")]) == 0
    out = capsys.readouterr().out
    assert f"{len(list(FIXTURES.glob('*.xml')))} examples" in out and "OK" in out
    assert main(["corpus", "import-h2sl", str(FIXTURES), str(tmp_path / "c")]) == 2   # exists
    assert "--force" in capsys.readouterr().err
    assert main(["corpus", "validate", str(tmp_path / "c")]) == 0
    assert main(["corpus", "export-h2sl", str(tmp_path / "c"), str(tmp_path / "x")]) == 0
    assert len(list((tmp_path / "x").glob("*.xml"))) == len(list(FIXTURES.glob("*.xml")))
    assert main(["corpus", "import-h2sl", str(tmp_path / "nowhere"), str(tmp_path / "d")]) == 2


def test_bad_xml_is_a_clear_error(tmp_path):
    (tmp_path / "a.xml").write_text("<root><instruction text='x'/>")
    with pytest.raises(H2slError, match="not valid XML"):
        read_h2sl_file(tmp_path / "a.xml")
    (tmp_path / "b.xml").write_text("<root><grammar/></root>")
    assert read_h2sl_file(tmp_path / "b.xml") is None


@pytest.mark.slow
@pytest.mark.parametrize("name,count", [("example_corpus", 34), ("navigation_corpus/objects_in_groups", 73),
                                        ("navigation_corpus/groups", 41), ("manipulation_corpus", 134)])
def test_reference_corpora_round_trip(tmp_path, name, count, reference):
    report = import_h2sl(reference("h2sl", *name.split("/")), tmp_path / "a")
    assert report.examples == count
    corpus, problems = validate_corpus(tmp_path / "a")
    assert problems == [] and len(corpus) == count
    export_h2sl(tmp_path / "a", tmp_path / "x")
    import_h2sl(tmp_path / "x", tmp_path / "b")
    b = load_corpus(tmp_path / "b")
    assert [(e.id, e.tree, e.utterance) for e in corpus] == [(e.id, e.tree, e.utterance) for e in b]

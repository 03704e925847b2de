"""Feature templates fire where they should and not where they should not."""

from __future__ import annotations

import numpy as np
import pytest

from dcg.errors import ConfigError
from dcg.space import build_symbol_space
from dcg.symbols import Symbol, parse_symbol
from dcg.tree import parse_tree
from dcg.world import world_from_dict
from features.featurizer import Featurizer
from features.geometry import relation_tables
from features.tables import symbol_atoms
from features.templates import T_CS, T_LS, T_WS, resolve_groups, stem
from features.vocab import unpack


def atoms_by_row(f: Featurizer, space, phrase_text: str, context_syms=()):
    """{row symbol text: set of (template, atom a, atom b, atom c) strings} for one phrase."""
    phrase = parse_tree(phrase_text)
    context = tuple(tuple(space.index[parse_symbol(s)] for s in child) for child in context_syms)
    rows, keys = f.phrase_keys(phrase, space, context)
    t, a, b, c = unpack(keys)
    names = f.vocab.atoms
    out: dict[str, set] = {s.text: set() for s in space.symbols}
    for r, ti, ai, bi, ci in zip(rows, t, a, b, c):
        out[space.symbols[r].text].add((int(ti), names[ai], names[bi], names[ci]))
    return out


def has(row_atoms, template, atom, sym_atom=None):
    return any(t == template and (atom in (a, c)) and (sym_atom is None or b == sym_atom)
               for t, a, b, c in row_atoms)


NP_HARMONY = "(NP (DT the) (NN harmony) (NN capsule))"


@pytest.fixture()
def full_space(paper_full):
    return build_symbol_space(paper_full)


def test_word_and_stem_atoms_cross_every_symbol(full_space):
    f = Featurizer()
    rows = atoms_by_row(f, full_space, NP_HARMONY)
    for sym, atoms in rows.items():
        assert has(atoms, T_LS, "w=capsule")
        assert has(atoms, T_LS, f"s={stem('capsule')}")
        assert has(atoms, T_LS, "L=NP")
        assert has(atoms, T_LS, "p=NN")
        assert has(atoms, T_LS, "wp=harmoni_capsul") or has(atoms, T_LS, f"wp={stem('harmony')}_{stem('capsule')}")
    assert has(rows["object(harmony)"], T_LS, "w=harmony", "object|object.type=capsule")
    assert has(rows["action(navigate,jem)"], T_LS, "w=harmony", "action|action=navigate")
    assert not has(rows["object(harmony)"], T_LS, "w=go")


def test_switched_off_groups_add_no_atoms(full_space):
    f = Featurizer({"words": False, "word_pairs": False, "world_names": False})
    rows = atoms_by_row(f, full_space, NP_HARMONY)
    atoms = set().union(*rows.values())
    assert not any(a.startswith(("w=", "wp=")) for _, a, _, _ in atoms)
    assert not any(t == T_WS for t, _, _, _ in atoms)
    assert any(a.startswith("s=") for _, a, _, _ in atoms)


def test_unknown_group_is_a_config_error():
    with pytest.raises(ConfigError, match="unknown feature group"):
        resolve_groups({"colour": True})


def test_world_names_fire_for_the_named_object_only(full_space):
    f = Featurizer()
    rows = atoms_by_row(f, full_space, NP_HARMONY)
    assert has(rows["object(harmony)"], T_WS, "name:object", "cls=object")
    assert has(rows["region(left,harmony)"], T_WS, "name:object")
    assert not any(t == T_WS and a.startswith("name") for t, a, _, _ in rows["object(jem)"])
    # multiword alias "node 2" is matched as a token sequence
    rows = atoms_by_row(f, full_space, "(NP (NN node) (CD 2))")
    assert has(rows["object(harmony)"], T_WS, "name:object")
    assert not any(t == T_WS and a == "name:object" for t, a, _, _ in rows["object(columbus)"])
    # "node" alone is only part of a name
    rows = atoms_by_row(f, full_space, "(NP (DT the) (NN node))")
    assert has(rows["object(harmony)"], T_WS, "name_part:object")
    assert not has(rows["object(harmony)"], T_WS, "name:object")


def test_subtree_names_are_a_separate_weaker_atom(full_space):
    f = Featurizer()
    rows = atoms_by_row(f, full_space, "(PP (TO to) " + NP_HARMONY + ")")
    assert has(rows["object(harmony)"], T_WS, "name_sub:object")
    assert not has(rows["object(harmony)"], T_WS, "name:object")


def test_names_no_training_world_had(paper_full):
    world = world_from_dict({**paper_full.to_dict(), "objects": paper_full.to_dict()["objects"] + [
        {"id": "esprit", "type": "capsule", "names": ["esprit", "esprit module"], "position": [0, 0, 0]}]})
    space = build_symbol_space(world)
    rows = atoms_by_row(Featurizer(), space, "(NP (DT the) (NN esprit) (NN module))")
    assert has(rows["object(esprit)"], T_WS, "name:object")
    assert not has(rows["object(jem)"], T_WS, "name:object")


def test_child_object_is_shared_with_candidates_about_it(full_space):
    f = Featurizer()
    rows = atoms_by_row(f, full_space, "(VP (VB go) (PP (TO to) (NP (NN harmony))))", [["object(harmony)"]])
    assert has(rows["action(navigate,harmony)"], T_CS, "sh:object.object>object", "cls=action")
    assert has(rows["object(harmony)"], T_CS, "same")
    assert not any(t == T_CS for t, *_ in rows["action(navigate,jem)"])


def test_child_relation_is_shared_with_regions_of_it(corpus):
    ex = next(e for e in corpus.tagged("paper") if e.id == "paper-07")
    space = corpus.space(ex.world)
    f = Featurizer()
    rows = atoms_by_row(f, space, "(NP (NP (DT the) (NN left)) (PP (IN of) (NP (DT the) (NN laptop))))",
                        [["spatial_relation(left)"], ["object(laptop)"]])
    assert has(rows["region(left,laptop)"], T_CS, "sh:spatial_relation.relation>relation")
    assert has(rows["region(left,laptop)"], T_CS, "sh:object.object>object")
    assert not has(rows["region(right,laptop)"], T_CS, "sh:spatial_relation.relation>relation")


def test_geometry_relation_holds_for_the_object_in_that_relation(corpus):
    ex = next(e for e in corpus.tagged("paper") if e.id == "paper-07")   # drill left of laptop
    space = corpus.space(ex.world)
    f = Featurizer()
    rows = atoms_by_row(f, space, "(NP (NP (DT the) (NN drill)) (PP (TO to) (NP (DT the) (NN left))))",
                        [["object(drill)"], ["region(left,laptop)"]])
    assert has(rows["object(drill)"], T_CS, "geo:holds", "cls=object")
    assert has(rows["object(drill)"], T_CS, "geo:best")
    assert not has(rows["object(camera)"], T_CS, "geo:holds")
    assert not has(rows["object(laptop)"], T_CS, "geo:holds")   # not left of itself
    off = atoms_by_row(Featurizer({"geometry": False}), space, "(NP (NP (DT the) (NN drill)))",
                       [["region(left,laptop)"]])
    assert not has(off["object(drill)"], T_CS, "geo:holds")


def test_relation_tables_dominant_axis_and_nearest(paper_full):
    rel = relation_tables(paper_full)
    ids = list(paper_full.ids)
    left = rel.relations.index("left")
    right = rel.relations.index("right")
    drill, laptop, camera = ids.index("drill"), ids.index("laptop"), ids.index("camera")
    assert rel.holds[left, drill, laptop] and not rel.holds[right, drill, laptop]
    assert rel.holds[right, camera, laptop] and not rel.holds[left, camera, laptop]
    near = rel.relations.index("near")
    assert rel.holds[near, drill, laptop]
    assert not rel.holds[near, ids.index("columbus"), laptop]


def test_containment_and_connection(full_space):
    f = Featurizer()
    rows = atoms_by_row(f, full_space, "(NP (NP (DT the) (NN laptop)))", [["region(inside,jem)"]])
    assert has(rows["object(laptop)"], T_CS, "topo:holds")
    assert not has(rows["object(columbus)"], T_CS, "topo:holds")
    rows = atoms_by_row(f, full_space, "(NP (DT the) (NN capsule))", [["region(connected,harmony)"]])
    assert has(rows["object(jem)"], T_CS, "topo:holds")
    assert not has(rows["object(laptop)"], T_CS, "topo:holds")


def test_coverage_tells_both_objects_from_one(full_space):
    f = Featurizer()
    rows = atoms_by_row(f, full_space, "(S (NP (NN node) (CD 2)) (VP (VBP are) (VBN attached)))",
                        [["object(harmony)", "object(jem)"], ["spatial_relation(connected)"]])
    assert has(rows["connected(harmony,jem)"], T_CS, "cover:all")
    assert has(rows["connected(columbus,harmony)"], T_CS, "cover:part")
    assert not has(rows["connected(columbus,harmony)"], T_CS, "cover:all")


def test_generic_and_nested_symbols(paper_full):
    grasp = Symbol.make("grasp", "drill", force="soft")
    assert set(symbol_atoms(grasp, paper_full, True)) == {
        "cls=grasp", "grasp|arg0.type=drill", "grasp|arg0.kind=item", "grasp|force=soft"}
    assert set(symbol_atoms(grasp, paper_full, True, object_types=False)) == {
        "cls=grasp", "grasp|arg0.kind=item", "grasp|force=soft"}
    nested = Symbol.make("where", Symbol.make("spatial_relation", "left"), Symbol.make("object", "laptop"))
    atoms = symbol_atoms(nested, paper_full, True)
    assert "where|arg0:spatial_relation.relation=left" in atoms
    assert "where|arg1:object.object.type=laptop" in atoms
    assert symbol_atoms(nested, paper_full, False) == ["cls=where"]
    # an extended space with such symbols featurises, and children share nested values
    space = build_symbol_space(paper_full).extended([grasp, nested])
    rows = atoms_by_row(Featurizer(), space, "(VP (VB grab) (NP (DT the) (NN drill)))", [["object(drill)"]])
    assert has(rows["grasp(drill,force=soft)"], T_CS, "sh:object.object>arg0")


def test_inference_matrix_matches_training_keys(trained, corpus, paper_examples):
    """The vectorised inference path builds exactly the features the training path does."""
    grounder, _ = trained
    f = grounder.featurizer
    for ex in paper_examples:
        space = corpus.space(ex.world)
        sets: dict[int, tuple[int, ...]] = {}
        for p in ex.tree.postorder():
            sets[id(p)] = tuple(sorted(space.index[s] for s in p.groundings))
            context = tuple(sets[id(c)] for c in p.phrases)
            rows, keys = f.phrase_keys(p, space, context)
            cols = f.index.lookup(keys)
            expected = set(zip(rows[cols >= 0].tolist(), cols[cols >= 0].tolist()))
            r2, c2, n_rows = f.phrase_rows(p, space, [context, context])
            got = set(zip(r2.tolist(), c2.tolist()))
            n = len(space)
            assert n_rows == 2 * n
            assert {(r, c) for r, c in got if r < n} == expected
            assert {(r - n, c) for r, c in got if r >= n} == expected
            assert len(got) == r2.size  # no duplicate nonzeros
            X = f.phrase_matrix(p, space, [context])
            assert X.shape == (n, f.n_features) and X.nnz == len(expected)
            assert np.all(X.data == 1)


@pytest.fixture()
def kit_space():
    return build_symbol_space(world_from_dict({
        "name": "kits", "robot": "astrobee",
        "objects": [
            {"id": "halo", "type": "capsule", "names": ["halo"], "position": [0, 0, 0]},
            {"id": "harmony", "type": "capsule", "names": ["harmony", "node 2"], "position": [5, 0, 0]},
            {"id": "us_lab", "type": "capsule", "names": ["us lab", "american laboratory"], "position": [9, 0, 0]},
            {"id": "columbus", "type": "capsule", "names": ["columbus", "european lab"], "position": [9, 5, 0]},
            {"id": "astrobee", "type": "robot", "in": "halo", "position": [0.2, 0, 0]},
            {"id": "medkit", "type": "medkit", "in": "halo", "position": [0.5, 0, 0]},
            {"id": "drill_1", "type": "drill", "in": "halo", "position": [0.5, 0.6, 0]},
            {"id": "drill_2", "type": "drill", "in": "halo", "position": [0.5, -0.6, 0]},
        ],
        "connections": [["halo", "harmony"], ["harmony", "us_lab"], ["harmony", "columbus"]],
    }))


def named_as(rows, kind):
    return sorted(sym for sym, atoms in rows.items()
                  if sym.startswith("object(") and has(atoms, T_WS, f"{kind}:object", "cls=object"))


def test_a_type_synonym_names_an_object_as_the_type_word_does(kit_space):
    f = Featurizer()
    for phrase in ("(NP (DT the) (NN medical) (NN kit))", "(NP (DT the) (NN med) (NN kit))", "(NP (DT the) (NN medkit))"):
        assert named_as(atoms_by_row(f, kit_space, phrase), "name") == ["object(medkit)"], phrase


def test_a_typo_one_edit_from_the_written_name_is_the_name(kit_space):
    # "harmoney" is two edits from the stem "harmoni" but one from "harmony"
    assert named_as(atoms_by_row(Featurizer(), kit_space, "(NP (NN harmoney))"), "name") == ["object(harmony)"]


def test_the_object_most_name_words_fit_is_the_one_named_in_part(kit_space):
    f = Featurizer()
    assert named_as(atoms_by_row(f, kit_space, "(NP (DT the) (JJ american) (NN lab))"), "name_part") == ["object(us_lab)"]
    assert named_as(atoms_by_row(f, kit_space, "(NP (DT the) (NN lab))"), "name_part") == ["object(columbus)",
                                                                                          "object(us_lab)"]


def test_a_direction_adjective_marks_the_extreme_named_object(kit_space):
    f = Featurizer()       # +y is left: drill_1 is the left one
    assert named_as(atoms_by_row(f, kit_space, "(NP (DT the) (JJ left) (NN drill))"), "extreme") == ["object(drill_1)"]
    assert named_as(atoms_by_row(f, kit_space, "(NP (DT the) (JJ right) (NN drill))"), "extreme") == ["object(drill_2)"]
    assert named_as(atoms_by_row(f, kit_space, "(NP (DT the) (JJ top) (NN drill))"), "extreme") == []
    assert named_as(atoms_by_row(Featurizer({"geometry": False}), kit_space,
                             "(NP (DT the) (JJ left) (NN drill))"), "extreme") == []


def test_an_id_typed_as_it_is_names_its_object(kit_space):
    assert named_as(atoms_by_row(Featurizer(), kit_space, "(NP (NN drill_2))"), "name") == ["object(drill_2)"]


def test_generic_name_words_only_break_ties(kit_space):
    # "laboratory" is part of the US lab's name, "european" of Columbus's: "the european
    # laboratory" is Columbus (a distinctive word outweighs a generic one)
    f = Featurizer()
    assert named_as(atoms_by_row(f, kit_space, "(NP (DT the) (JJ european) (NN laboratory))"),
                    "name_part") == ["object(columbus)"]

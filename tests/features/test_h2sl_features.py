"""The selection, container, number and colour features (features.selection) on hand-checked
h2sl fixtures, and their gating to h2sl spaces. bench/bench_h2sl.py's fold rule and CV JSON are
tested in tests/bench/test_bench_h2sl.py."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from dcg.corpora.h2sl import import_h2sl
from dcg.corpus import load_corpus
from dcg.h2sl_space import OBSERVED_SPACE_KEY, generate_space, scrape_dictionary
from dcg.space import build_symbol_space
from dcg.symbols import parse_symbol
from dcg.world import load_world
from features.featurizer import Featurizer
from features.selection import DIRECTIONS, number_of, object_ranks, set_atoms
from train.dataset import build_training_rows

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "h2sl"
ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    out = tmp_path_factory.mktemp("h2slf") / "corpus"
    import_h2sl(FIXTURES, out)
    return load_corpus(out)


@pytest.fixture(scope="module")
def dictionary(corpus):
    return scrape_dictionary((e.world, e.tree) for e in corpus)


def _example(corpus, eid):
    return next(e for e in corpus if e.id == eid)


def _phrase(ex, words):
    return next(p for p in ex.tree.postorder() if " ".join(p.tokens()) == words)


def _atoms_by_symbol(f, space, rows, atoms):
    names = f.vocab.atoms
    out: dict[str, set[str]] = {}
    for r, a in zip(rows.tolist(), atoms.tolist()):
        out.setdefault(space.symbols[r].text, set()).add(names[a])
    return out


def test_number_words():
    assert [number_of(w) for w in ("five", "fifth", "5", "5th", "2nd", "pair", "last", "cone")] == \
        [5, 5, 5, 5, 2, 2, None, None]


def test_ranks_hand_checked(corpus):
    world = _example(corpus, "oig_0001").world      # cones at y = 2.71, -0.55, -2.57; robot at 0
    r = object_ranks(world)
    ids = [o.id for o in world.objects]
    rank = {d: dict(zip(ids, r.rank[DIRECTIONS.index(d)].tolist())) for d in DIRECTIONS}
    assert [rank["left"][c] for c in ("cone0", "cone1", "cone2")] == [1, 2, 3]
    assert [rank["right"][c] for c in ("cone0", "cone1", "cone2")] == [3, 2, 1]
    # distances to the robot 4.85, 4.64, 4.95
    assert [rank["near"][c] for c in ("cone0", "cone1", "cone2")] == [2, 1, 3]
    assert [rank["far"][c] for c in ("cone0", "cone1", "cone2")] == [2, 3, 1]
    assert rank["center"]["cone1"] == 1
    assert r.count[ids.index("cone0")] == 3 and r.count[ids.index("husky")] == 1


def test_set_atoms_hand_checked(corpus):
    world = _example(corpus, "oig_0001").world
    assert set_atoms("container", "object_ids", "cone0,cone1,cone2", world) == [
        ("container|object_ids.set.type=cone", False), ("container|object_ids.set.size=3", False),
        ("container|object_ids.set.whole=yes", True), ("container|object_ids.set.shape=row", True)]
    assert set_atoms("container", "object_ids", "cone0,cone1", world)[2] == \
        ("container|object_ids.set.whole=no", True)


def test_superlative_picks_the_leftmost(corpus, dictionary):
    ex = _example(corpus, "oig_0001")
    space = generate_space(ex.world, dictionary)
    f = Featurizer()
    t = f.tables(space)
    assert t.selection is not None
    rows, atoms = f._world_entries(_phrase(ex, "the leftmost cone"), t)
    got = _atoms_by_symbol(f, space, rows, atoms)
    assert "sel:hit" in got["object(cone0)"]
    assert "sel:miss" in got["object(cone1)"] and "sel:miss" in got["object(cone2)"]
    assert not any(a in ("sel:hit", "sel:miss") for s, v in got.items() for a in v
                   if not s.startswith("object(cone"))
    # sets that are the first |S| cones from the left
    assert "sel:top" in got['container(container_type=group,object_ids="cone0,cone1")']
    assert "sel:top" not in got.get('container(container_type=group,object_ids="cone1,cone2")', set())
    # "cones": the sets of cones are named by their member type
    rows, atoms = f._world_entries(_phrase(ex, "cones"), t)
    got = _atoms_by_symbol(f, space, rows, atoms)
    assert "settype" in got['container(container_type=group,object_ids="cone0,cone1,cone2")']


def test_index_and_direction_from_two_children(corpus, dictionary):
    ex = _example(corpus, "oig_0010")       # "the second cone from the right" -> cone2
    space = generate_space(ex.world, dictionary)
    f = Featurizer()
    t = f.tables(space)
    top = ex.tree
    context = tuple(tuple(sorted(space.index[s] for s in c.groundings)) for c in top.phrases)
    rows, atoms = f._context_entries(t, context)
    got = _atoms_by_symbol(f, space, rows, atoms)
    assert {"csel:hit", "crank=2"} <= got["object(cone2)"]
    assert "csel:miss" in got["object(cone3)"] and "crank=1" in got["object(cone3)"]
    assert "crank=last" in got["object(cone0)"]
    assert not any("csel:hit" in v for s, v in got.items() if s != "object(cone2)")


def test_membership_of_a_child_set(corpus, dictionary):
    ex = _example(corpus, "oig_0001")
    space = generate_space(ex.world, dictionary)
    f = Featurizer()
    t = f.tables(space)
    group = space.index[parse_symbol('container(container_type=group,object_ids="cone0,cone1,cone2")')]
    rows, atoms = f._context_entries(t, ((group,),))
    got = _atoms_by_symbol(f, space, rows, atoms)
    assert "mem:in" in got["object(cone0)"] and "mem:in" not in got.get("object(husky)", set())
    assert "mem:sub" in got['container(container_type=group,object_ids="cone0,cone1")']
    row_type = space.index[parse_symbol("container_type(container_type=row)")]
    rows, atoms = f._context_entries(t, ((row_type,), (group,)))
    got = _atoms_by_symbol(f, space, rows, atoms)
    # "the row of cones": the row container agrees with the child's container_type row
    assert "mem:agree" in got['container(container_type=row,object_ids="cone0,cone1,cone2")']
    assert "mem:agree" not in got.get('container(container_type=group,object_ids="cone0,cone1,cone2")', set())


def test_features_are_off_outside_h2sl_spaces(corpus, dictionary):
    astrobee = load_world(ROOT / "configs" / "worlds" / sorted(p.name for p in (ROOT / "configs" / "worlds")
                                                                 .glob("*.yaml"))[0])
    space = build_symbol_space(astrobee)
    assert OBSERVED_SPACE_KEY not in space.cache
    f = Featurizer()
    assert f.tables(space).selection is None
    assert not any(a.startswith(("sel:", "mem:", "csel:", "crank", "numword", "setsize", "colword"))
                   or ".set." in a or ".color=" in a for a in f.vocab.atoms)
    off = Featurizer({"selection": False, "containers": False, "numbers": False, "colours": False})
    ex = _example(corpus, "oig_0001")
    assert off.tables(generate_space(ex.world, dictionary)).selection is None


def test_colour_atoms(corpus, dictionary):
    ex = _example(corpus, "grp_0012")          # "the four white chairs to the robot 's left"
    space = generate_space(ex.world, dictionary)
    f = Featurizer()
    t = f.tables(space)
    colours = {o.id: c for o, c in zip(space.world.objects, t.selection.colour.tolist())}
    white = sorted(o for o, c in colours.items() if c == "white")
    assert white
    rows, atoms = f._world_entries(_phrase(ex, "the four white chairs"), t)
    got = _atoms_by_symbol(f, space, rows, atoms)
    assert all("colword" in got[f"object({o})"] for o in white)
    assert any(".color=white" in a for a in f.vocab.atoms)


# --- the fast paths (issue 18's time budgets) give the same numbers as the plain ones ----------

@pytest.fixture(scope="module")
def fitted(corpus, dictionary):
    """A featurizer fitted on the fixture corpus, random weights, and each example's space."""
    spaces = {e.id: generate_space(e.world, dictionary) for e in corpus}
    f = Featurizer()
    rows = build_training_rows(f, list(corpus), lambda w: next(spaces[e.id] for e in corpus if e.world is w))
    f.freeze_with(rows.feature_keys)
    coef = np.random.default_rng(18).normal(size=rows.feature_keys.size)
    return f, coef, spaces, f.to_state()


def _contexts_of(ex, space):
    """For each phrase of the gold tree: the gold child context, an empty one, and one that
    swaps the children's sets (unordered, two child symbols in one child)."""
    sets: dict[int, tuple[int, ...]] = {}
    for p in ex.tree.postorder():
        sets[id(p)] = tuple(sorted(space.index[s] for s in p.groundings))
        gold = tuple(sets[id(c)] for c in p.phrases)
        merged = tuple(tuple(sorted({g for c in gold for g in c})) for _ in gold)
        yield p, [gold, tuple(() for _ in gold), merged, gold[::-1]]


def _ambiguous(space, context) -> bool:
    """A child grounds several objects at once (the ``amb`` entries)."""
    return any(sum(space.symbols[g].cls == "object" for g in child) > 1 for child in context)


def test_linear_logits_match_the_feature_matrix(corpus, fitted):
    f, coef, spaces, _ = fitted
    checked = 0
    for ex in corpus:
        space = spaces[ex.id]
        for p, contexts in _contexts_of(ex, space):
            contexts = [c for c in contexts if not _ambiguous(space, c)]
            z = f.linear_logits(p, space, contexts, coef, 0.25)
            X = f.phrase_matrix(p, space, contexts)
            assert np.allclose(z.ravel(), X @ coef + 0.25, rtol=0, atol=1e-9)
            checked += 1
    assert checked > 40


def test_feature_matrix_has_the_ambiguity_entries(corpus, fitted):
    """Featurizer.phrase_rows (the feature-matrix path: the neural model, fast_linear off) has the
    amb entries of a child that grounds several objects, as training and linear_logits do."""
    f, coef, spaces, _ = fitted
    amb = f.vocab.id("amb")
    checked = 0
    for ex in corpus:
        space = spaces[ex.id]
        for p, contexts in _contexts_of(ex, space):
            for c in contexts:
                if _ambiguous(space, c):
                    z = f.linear_logits(p, space, [c], coef, 0.25)
                    assert np.allclose(z.ravel(), f.phrase_matrix(p, space, [c]) @ coef + 0.25, rtol=0, atol=1e-9)
                    checked += 1
    assert amb >= 0 and checked > 10


def test_merged_entries_equal_sorted_entries(corpus, fitted, monkeypatch):
    """Child and world entries merged from cached sorted parts are those of sorting them all."""
    import features.featurizer as featurizer_module

    _, _, spaces, (meta, arrays) = fitted
    plain, merged = Featurizer.from_state(meta, arrays), Featurizer.from_state(meta, arrays)
    for ex in corpus:
        space = spaces[ex.id]
        for p, contexts in _contexts_of(ex, space):
            for f, threshold in ((plain, 10**9), (merged, 0)):
                monkeypatch.setattr(featurizer_module, "_MERGE_MIN_ENTRIES", threshold)
                t = f.tables(space)
                f.__dict__.setdefault("out", []).append(
                    [f._world_entries(p, t)] + [f._context_entries(t, c) for c in contexts])
    assert len(plain.out) == len(merged.out) > 40
    for a, b in zip(plain.out, merged.out):
        for (ra, aa), (rb, ab) in zip(a, b):
            assert np.array_equal(ra, rb) and np.array_equal(aa, ab)


def test_union_sorted_is_the_sorted_union():
    from features.featurizer import union_sorted

    rng = np.random.default_rng(3)
    for _ in range(200):
        parts = [np.unique(rng.integers(0, 60, size=int(rng.integers(0, 30)))) for _ in range(int(rng.integers(0, 5)))]
        want = np.unique(np.concatenate(parts)) if parts else np.zeros(0, dtype=np.int64)
        assert np.array_equal(union_sorted(parts), want)


def test_context_plan_counts_or_sorts_the_same():
    from features.featurizer import context_plan

    rng = np.random.default_rng(5)
    rows = np.sort(rng.integers(0, 50, size=300))
    atoms = rng.integers(0, 40, size=300)
    sig = rng.integers(0, 7, size=50)
    counted = context_plan(rows, atoms, 41, sig)          # many entries per atom id: counting
    sorted_ = context_plan(rows, atoms, 10**6, sig)       # few: sorting
    for name in ("rows", "atoms", "local", "sig"):
        assert np.array_equal(getattr(counted, name), getattr(sorted_, name)), name
    assert np.array_equal(counted.atoms[counted.local], atoms)
    assert np.array_equal(counted.atoms, np.unique(atoms)) and np.array_equal(counted.sig, sig[rows])


def test_row_signatures_group_equal_atom_sequences(corpus, fitted):
    """Rows of one signature have the same atoms in the same order, by symbol atoms and by
    context atoms, also when the context atoms do not follow the symbol signatures."""
    import dataclasses

    from features.featurizer import space_signatures

    f, _, spaces, _ = fitted

    def sequences(indptr, atoms):
        return [tuple(atoms[indptr[r]:indptr[r + 1]].tolist()) for r in range(indptr.size - 1)]

    def check(t, sig):
        for rs, seq in ((sig.sym, sequences(t.sym_indptr, t.sym_atoms)),
                        (sig.ctx, sequences(t.ctx_indptr, t.ctx_atoms))):
            assert len({seq[r] for r in range(len(seq))}) == rs.n
            by_sig: dict[int, tuple] = {}
            for r, s in enumerate(rs.local.tolist()):
                assert by_sig.setdefault(s, seq[r]) == seq[r]
            for s, atoms in by_sig.items():       # the signature's entries are its atoms, in order
                assert tuple(rs.uniq[rs.uniq_local[rs.entry_sig == s]].tolist()) == atoms

    for ex in corpus:
        t = f.tables(spaces[ex.id])
        check(t, space_signatures(t))
        # rows of one symbol signature with different context atoms: the exact grouping
        counts = np.diff(t.ctx_indptr)
        r = int(np.flatnonzero(counts >= 2)[0])
        ctx = t.ctx_atoms.copy()
        ctx[t.ctx_indptr[r]:t.ctx_indptr[r + 1]] = ctx[t.ctx_indptr[r]:t.ctx_indptr[r + 1]][::-1]
        odd = dataclasses.replace(t, ctx_atoms=ctx)
        check(odd, space_signatures(odd))


def test_ranks_in_sets_equal_one_set_at_a_time():
    from features.selection import _rank_in, ranks_in_sets

    rng = np.random.default_rng(7)
    for n in (1, 2, 5, 12):
        scores = rng.integers(-3, 4, size=(len(DIRECTIONS), n)).astype(float)     # many ties
        members = rng.random((40, n)) < 0.5
        members[0] = False
        want = np.stack([_rank_in(scores, m) for m in members])
        assert np.array_equal(ranks_in_sets(scores, members), want)
        assert np.array_equal(ranks_in_sets(scores, members, chunk_cells=1), want)   # one set a step


def test_set_tables_agree_with_each_set_described_alone(corpus, dictionary):
    from features.selection import SetDescriber, _rank_in, _scores

    checked = 0
    for ex in corpus:
        t = Featurizer().tables(generate_space(ex.world, dictionary))
        if t.selection is None or not t.selection.sets.n:
            continue
        sets, world = t.selection.sets, ex.world
        describe = SetDescriber(world).describe
        scores, known = _scores(world)
        ranks = object_ranks(world).rank
        for k, value in enumerate(sets.values):
            d = describe(value)
            assert (sets.member_type[k], bool(sets.whole_type[k]), sets.shape[k], int(sets.size[k])) == \
                (d.member_type, d.whole, d.shape, d.size)
            m = sets.members[k]
            assert np.array_equal(sets.rank[k], _rank_in(scores, m & known))
            top = (ranks[:, m] >= 1).all(axis=1) & (ranks[:, m] <= sets.size[k]).all(axis=1)
            assert np.array_equal(sets.top[:, k], top)
            checked += 1
    assert checked > 5


def test_table_atoms_equal_each_symbol_read_alone(corpus, dictionary):
    """build_tables reads repeated parts once; the atoms are those of reading each symbol afresh."""
    from features.selection import colour_of
    from features.tables import _atoms_with_flags, flat_values

    for ex in corpus:
        space = generate_space(ex.world, dictionary)
        f = Featurizer()
        t = f.tables(space)
        colours = colour_of(space.world)
        names = f.vocab.atoms
        for r, sym in enumerate(space.symbols):
            atoms, flags = _atoms_with_flags(sym, space.world, True, list(flat_values(sym, space.world)),
                                             True, colours)
            assert [names[a] for a in t.sym_atoms[t.sym_indptr[r]:t.sym_indptr[r + 1]].tolist()] == atoms
            assert [names[a] for a in t.ctx_atoms[t.ctx_indptr[r]:t.ctx_indptr[r + 1]].tolist()] == \
                [a for a, flag in zip(atoms, flags) if flag]


def test_generated_space_orders_as_from_symbols(corpus, dictionary):
    from dcg.space import SymbolSpace

    for ex in corpus:
        space = generate_space(ex.world, dictionary)
        plain = SymbolSpace.from_symbols(ex.world, list(space.symbols) + list(space.symbols[:3]))
        assert space.symbols == plain.symbols and space.index == plain.index

"""One definition each: random station layouts (dcg.layout), graph search (dcg.graph), spatial words (dcg.spatial)."""

import random

import numpy as np
import pytest

import dcg.fragment
import dcg.corpora.synth
from dcg import spatial
from dcg.graph import adjacency, reachable, route
from dcg.layout import DIRECTIONS_3D, grow_docked, grow_frontier, numpy_draw
from dcg.symbols import SPATIAL_RELATIONS
from dcg.world import world_from_dict


def _connected(layout) -> bool:
    adj = adjacency((str(a), str(b)) for a, b in layout.tree)
    return len(layout.cells) == 1 or set(reachable(adj, "0")) == {str(k) for k in range(len(layout.cells))}


@pytest.mark.parametrize("seed", range(5))
def test_docked_layouts_are_trees_of_unit_steps_on_distinct_cells(seed):
    layout = grow_docked(25, numpy_draw(np.random.default_rng(seed)))
    assert len(set(layout.cells)) == 25 and len(layout.tree) == 24 and _connected(layout)
    for a, b in layout.tree:
        assert a < b and tuple(np.subtract(layout.cells[b], layout.cells[a])) in DIRECTIONS_3D
    for i, j in layout.cycle_candidates():
        assert (i, j) not in layout.tree and (j, i) not in layout.tree
        assert sum(np.subtract(layout.cells[j], layout.cells[i])) == 1


def test_the_same_draws_give_the_same_layout_from_numpy_or_the_standard_library():
    assert grow_docked(12, random.Random(4).randrange) == grow_docked(12, random.Random(4).randrange)
    assert grow_docked(12, numpy_draw(np.random.default_rng(4))) == \
        grow_docked(12, numpy_draw(np.random.default_rng(4)))
    assert grow_docked(1, random.Random(0).randrange).cells == ((0, 0, 0),)


@pytest.mark.parametrize("n", [1, 2, 9, 30])
def test_frontier_layouts_stay_on_the_grid_and_are_connected(n):
    side = int(np.ceil(np.sqrt(n))) + 1
    layout = grow_frontier(n, numpy_draw(np.random.default_rng(n)), side)
    assert len(set(layout.cells)) == n and _connected(layout)
    assert all(0 <= v < side for c in layout.cells for v in c)
    with pytest.raises(ValueError):
        grow_frontier(10, numpy_draw(np.random.default_rng(0)), 3)


def test_graph_search_breadth_first_with_sorted_ties():
    adj = adjacency([("a", "c"), ("a", "b"), ("b", "d"), ("c", "d")], nodes=["e"])
    assert adj == {"a": ["b", "c"], "b": ["a", "d"], "c": ["a", "d"], "d": ["b", "c"], "e": []}
    assert reachable(adj, "a") == ("a", "b", "c", "d")
    assert reachable(adj, "e") == ("e",)
    assert route(adj, "a", "d") == ("a", "b", "d")
    assert route(adj, "a", "e") == () and route(adj, "e", "e") == ("e",)


def test_spatial_words_have_one_definition_importable_from_the_old_places():
    for name in ("NEAR_DISTANCE", "DIRECTIONAL_MIN", "DOMINANCE", "DIRECTIONAL_MAX_DISTANCE", "relation_holds"):
        assert getattr(dcg.fragment, name) is getattr(spatial, name)
        assert getattr(dcg.corpora.synth, name) is getattr(spatial, name)
    assert SPATIAL_RELATIONS is spatial.SPATIAL_RELATIONS
    assert set(spatial.SIMPLE_SPATIAL.values()) <= set(SPATIAL_RELATIONS)


def test_relation_holds_uses_fixed_thresholds():
    w = world_from_dict({"name": "t", "objects": [
        {"id": "lab", "type": "capsule"},
        {"id": "laptop", "type": "laptop", "in": "lab", "position": [0.0, 0.0, 0.0]},
        {"id": "a", "type": "drill", "in": "lab", "position": [0.0, spatial.NEAR_DISTANCE, 0.0]},
        {"id": "b", "type": "drill", "in": "lab", "position": [0.0, 1.2, 1.0]},          # diagonal
        {"id": "c", "type": "drill", "in": "lab", "position": [0.0, -3.0, 0.0]},         # too far
        {"id": "d", "type": "drill", "in": "lab", "position": [0.0, -0.1, 0.0]},         # too small
    ]})
    holds = spatial.relation_holds
    assert holds(w, "near", "a", "laptop") and holds(w, "left", "a", "laptop")
    assert not holds(w, "near", "b", "laptop") and not holds(w, "left", "b", "laptop")
    assert not holds(w, "above", "b", "laptop")
    assert not holds(w, "right", "c", "laptop") and not holds(w, "right", "d", "laptop")
    assert holds(w, "near", "d", "laptop") and holds(w, "inside", "a", "lab")
    assert not holds(w, "near", "laptop", "laptop")

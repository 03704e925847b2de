import textwrap

import numpy as np
import pytest

from dcg.errors import WorldError
from dcg.space import build_symbol_space
from dcg.symbols import parse_symbol
from dcg.world import load_world, resolve_world, world_from_dict
from robustness_helpers import assert_refused


def test_paper_worlds_load(paper_full, paper_partial, iss_world):
    assert paper_full.capsule_ids == ("jem", "harmony", "columbus")
    assert paper_full.is_connected("harmony", "columbus")
    assert not paper_partial.is_connected("harmony", "columbus")
    assert paper_full.robot == "astrobee" and paper_full.robot_capsule == "jem"
    assert set(iss_world.capsule_ids) == {"jem", "harmony", "columbus", "us_lab", "node1", "node3", "cupola"}
    assert iss_world["harmony"].names[:2] == ("harmony", "node 2")
    assert iss_world.capsule_of("screwdriver") == "us_lab"  # through the toolbox


def test_frame_maps_iss_axes_to_front_left_up(paper_full):
    pos, known = paper_full.positions()
    ids = list(paper_full.ids)
    drill, laptop, camera = (pos[ids.index(k)] for k in ("drill", "laptop", "camera"))
    assert known.all()
    assert drill[1] > laptop[1] > camera[1]   # drill left of laptop, camera right of it


def test_updates_return_new_worlds(paper_partial):
    w2 = paper_partial.with_connection("columbus", "harmony")
    assert w2.is_connected("harmony", "columbus") and not paper_partial.is_connected("harmony", "columbus")
    w3 = paper_partial.with_location("drill", "harmony")
    assert w3.capsule_of("drill") == "harmony" and paper_partial.capsule_of("drill") == "jem"
    with pytest.raises(WorldError, match="itself"):
        paper_partial.with_connection("jem", "jem")
    with pytest.raises(WorldError, match="not a capsule"):
        paper_partial.with_connection("jem", "laptop")
    with pytest.raises(WorldError, match="no object"):
        paper_partial.with_location("drill", "airlock")


def test_with_position_moves_an_object(paper_partial):
    import numpy as np

    w = paper_partial.with_position("astrobee", np.array([10.9, 4.9, 4.8]))
    assert w["astrobee"].position == (10.9, 4.9, 4.8) and type(w["astrobee"].position[0]) is float
    assert paper_partial["astrobee"].position == (9.816, -9.806, 4.293)
    assert w.with_position("astrobee", None)["astrobee"].position is None
    with pytest.raises(WorldError, match="no object"):
        paper_partial.with_position("nothing", (0, 0, 0))
    with pytest.raises(WorldError, match="astrobee.position: must be a list of three numbers"):
        paper_partial.with_position("astrobee", (1, 2))


def _write(tmp_path, text):
    p = tmp_path / "w.yaml"
    p.write_text(textwrap.dedent(text))
    return p


BASE = """
name: t
objects:
  - {id: a, type: capsule}
  - {id: b, type: capsule}
  - {id: bot, type: robot, in: a}
"""


@pytest.mark.parametrize("extra,pattern", [
    ("connections: [[a, zz]]", r"connections\[0\]: unknown id 'zz'"),
    ("connections: [[a, a]]", r"connections\[0\]: capsule 'a' is connected to itself"),
    ("connections: [[a, bot]]", r"not a capsule"),
    ("connections: [a]", r"connections\[0\]: must be a pair"),
    ("colour: red", r"colour: unknown key"),
])
def test_bad_worlds_name_the_key(tmp_path, extra, pattern):
    p = _write(tmp_path, BASE + extra + "\n")
    with pytest.raises(WorldError, match=pattern) as e:
        load_world(p)
    assert str(p) in str(e.value)


@pytest.mark.parametrize("objects,pattern", [
    ("  - {id: a, type: capsule}\n  - {id: a, type: capsule}\n", r"objects\[1\].id: duplicate id 'a'"),
    ("  - {id: a, type: capsule}\n  - {id: x, type: drill, in: nowhere}\n", r"objects\[1\].in: unknown id 'nowhere'"),
    ("  - {id: a, type: capsule, position: [1, 2]}\n", r"objects\[0\].position: must be a list of three numbers"),
    ("  - {id: a, type: capsule, position: [1, 2, x]}\n", r"objects\[0\].position"),
    ("  - {id: a, type: capsule, colour: red}\n", r"objects\[0\].colour: unknown key"),
    ("  - {id: a}\n", r"objects\[0\].type: is required"),
    ("  - {id: x, type: box, in: y}\n  - {id: y, type: box, in: x}\n", r"containment cycle"),
])
def test_bad_objects_name_the_key(tmp_path, objects, pattern):
    p = _write(tmp_path, "name: t\nobjects:\n" + objects)
    with pytest.raises(WorldError, match=pattern):
        load_world(p)


def test_not_yaml_and_missing_file(tmp_path):
    assert_refused(load_world, tmp_path / "bad.yaml", "objects: [ {id: a\n", WorldError,
                   r"bad.yaml:\d+: not valid YAML")
    assert_refused(load_world, tmp_path / "none.yaml", None, WorldError, "not found")
    with pytest.raises(WorldError, match="not found"):
        resolve_world("no_such_world")


def test_world_save_round_trip(tmp_path, iss_world):
    iss_world.save(tmp_path / "iss.yaml")
    again = load_world(tmp_path / "iss.yaml")
    assert again.to_dict() == iss_world.to_dict()
    assert again.frame == iss_world.frame


def test_symbol_space_of_paper_world(paper_full):
    space = build_symbol_space(paper_full)
    counts = space.counts()
    assert counts["object"] == 7 and counts["object_type"] == 5
    assert counts["connected"] == 3          # unordered capsule pairs
    assert counts["action"] == 3 + 3         # navigate to 3 capsules, pick up 3 objects
    assert parse_symbol("connected(columbus,harmony)") in space
    assert parse_symbol("region(left,laptop)") in space
    assert parse_symbol("region(connected,laptop)") not in space   # only capsules connect
    assert parse_symbol("action(pickup,jem)") not in space
    assert parse_symbol("located(drill,jem)") in space
    talk = sum(n for cls, n in counts.items() if cls.startswith("ask_") or cls in ("negated", "speech_act"))
    assert talk == 35                        # questions, negated commands, speech acts
    task = sum(1 for s in space if s.kind in ("task", "task_part"))
    assert task == 56                        # dcg.space.task_space_symbols over 3 capsules
    assert 70 <= len(space) - talk - task <= 110    # the paper: about 77 symbols per example
    again = build_symbol_space(paper_full)
    assert again.symbols == space.symbols    # canonical order
    assert [space.index_of(s) for s in space] == list(range(len(space)))


def test_inline_world_and_containers():
    w = world_from_dict({"objects": [
        {"id": "lab", "type": "capsule"}, {"id": "tb", "type": "toolbox", "in": "lab"},
        {"id": "sd", "type": "screwdriver", "in": "tb"}]})
    space = build_symbol_space(w)
    assert parse_symbol("located(sd,tb)") in space
    assert parse_symbol("located(tb,sd)") not in space   # a screwdriver holds nothing
    assert np.asarray(w.positions()[1]).sum() == 0


def test_atomic_writes_leave_the_whole_file_and_no_temporary(tmp_path):
    import stat

    from dcg.world import atomic_write_bytes, atomic_write_text

    target = tmp_path / "sub" / "out.txt"
    assert atomic_write_text(target, "old") == target
    atomic_write_bytes(target, b"new \xc3\xa9")
    assert target.read_text(encoding="utf-8") == "new é"
    assert stat.S_IMODE(target.stat().st_mode) == 0o644
    assert [p.name for p in target.parent.iterdir()] == ["out.txt"]

    with pytest.raises(TypeError):
        atomic_write_bytes(target, "not bytes")   # type: ignore[arg-type]
    assert target.read_text(encoding="utf-8") == "new é"
    assert [p.name for p in target.parent.iterdir()] == ["out.txt"]


def test_atomic_directory_replaces_whole_or_not_at_all(tmp_path):
    from dcg.world import atomic_directory

    target = tmp_path / "model"
    with atomic_directory(target) as d:
        (d / "a").write_text("1")
    assert sorted(p.name for p in target.iterdir()) == ["a"]
    with pytest.raises(RuntimeError):
        with atomic_directory(target) as d:
            (d / "b").write_text("2")
            raise RuntimeError("half-written")
    assert sorted(p.name for p in target.iterdir()) == ["a"]
    with atomic_directory(target) as d:
        (d / "c").write_text("3")
    assert sorted(p.name for p in target.iterdir()) == ["c"]
    assert [p.name for p in tmp_path.iterdir()] == ["model"]


def test_reachable_and_route_over_known_connections(paper_full, paper_partial):
    assert paper_full.reachable_from("jem") == ("jem", "harmony", "columbus")
    assert paper_full.route("jem", "columbus") == ("jem", "harmony", "columbus")
    assert paper_partial.reachable_from("jem") == ("jem", "harmony")
    assert paper_partial.route("jem", "columbus") == ()
    assert paper_partial.route("columbus", "columbus") == ("columbus",)

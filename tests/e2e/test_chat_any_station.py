"""Issue 16: `dcg chat` flies worlds the user writes, whose capsule ids are not the ISS station file's:
the simulator derives the station's geometry from the world."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from pipeline.sim.geometry import load_station

ROOT = Path(__file__).resolve().parents[2]

US_SEGMENT = """
name: us_segment
robot: astrobee
objects:
  - {id: destiny, type: capsule, names: [destiny, us lab], position: [0.0, 0.0, 0.0], size: [8.0, 2.2, 2.2]}
  - {id: unity, type: capsule, names: [unity, node one], position: [7.0, 0.0, 0.0]}
  - {id: tranquility, type: capsule, names: [tranquility, node three], position: [7.0, 5.0, 0.0]}
  - {id: cupola, type: capsule, names: [cupola], position: [7.0, 5.0, 3.0], size: [1.6, 1.6, 1.6]}
  - {id: leonardo, type: capsule, names: [leonardo], position: [12.0, 0.0, 0.0], size: [4.0, 2.5, 2.5]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: leonardo, position: [12.5, 0.2, 0.0]}
  - {id: drill, type: drill, in: cupola}
connections:
  - [leonardo, unity]
  - [destiny, unity]
  - [unity, tranquility]
  - [tranquility, cupola]
"""

GATEWAY = """
name: gateway
robot: astrobee
objects:
  - {id: halo, type: capsule, names: [halo], position: [0.0, 0.0, 0.0], size: [6.0, 3.0, 3.0]}
  - {id: esprit, type: capsule, names: [esprit], position: [0.0, 5.5, 0.0]}
  - {id: ihab, type: capsule, names: [ihab], position: [7.5, 0.0, 0.0], size: [5.0, 3.0, 3.0]}
  - {id: airlock, type: capsule, names: [airlock], position: [7.5, 0.0, -4.0], size: [2.0, 2.0, 3.0]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: esprit}
  - {id: camera, type: camera, in: airlock}
connections:
  - [halo, esprit]
  - [halo, ihab]
"""


def _chat(model, world_text, lines, tmp_path, *extra):
    world = tmp_path / "world.yaml"
    world.write_text(world_text)
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "chat", "--model", str(model), "--world",
                           str(world), "--json", *extra], input="\n".join(lines) + "\n", capture_output=True,
                          text=True, env=dict(os.environ), cwd=ROOT, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return [json.loads(line) for line in proc.stdout.splitlines()]


def test_the_capsule_ids_are_not_the_station_files():
    iss = set(load_station().capsule_ids)
    assert not {"destiny", "unity", "tranquility", "leonardo"} & iss
    assert not {"halo", "esprit", "ihab", "airlock"} & iss


def test_a_long_route_flies(corpus_model, tmp_path):
    [r] = _chat(corpus_model, US_SEGMENT, ["go to the cupola"], tmp_path)
    assert r["symbols"] == ["action(navigate,cupola)"]
    assert r["success"] is True, r["reply"]
    assert r["path"] == ["leonardo", "unity", "tranquility", "cupola"]
    assert "Done: I flew Leonardo → Unity → Tranquility → Cupola" in r["reply"]
    assert "cannot fly" not in r["reply"]


def test_a_fetch_flies_and_the_robot_carries_the_object(corpus_model, tmp_path):
    saved = tmp_path / "after.yaml"
    fetch, back = _chat(corpus_model, US_SEGMENT, ["pick up the drill", "go to destiny"], tmp_path,
                        "--save-world", str(saved))
    assert fetch["symbols"] == ["action(pickup,drill)"]
    assert fetch["success"] is True and fetch["path"] == ["leonardo", "unity", "tranquility", "cupola"]
    assert "picked up the drill" in fetch["reply"]
    assert back["success"] is True and back["path"] == ["cupola", "tranquility", "unity", "destiny"]
    from dcg.world import load_world
    after = load_world(saved)
    assert after["astrobee"].inside == "destiny" and after["drill"].inside == "astrobee"


def test_repair_by_declaration_flies_through_the_declared_hatch(corpus_model, tmp_path):
    ask, declared = _chat(corpus_model, GATEWAY, ["go to the airlock", "the airlock is connected to the ihab"],
                          tmp_path)
    assert ask["realizable"] is False and ask["question"] and ask["success"] is None
    assert declared["symbols"] == ["connected(airlock,ihab)"]
    assert declared["success"] is True, declared["reply"]
    assert declared["path"] == ["esprit", "halo", "ihab", "airlock"]


def test_a_world_whose_capsules_collide_is_refused_in_words(corpus_model, tmp_path):
    text = GATEWAY.replace("position: [0.0, 5.5, 0.0]", "position: [2.0, 1.0, 0.0]")
    [r] = _chat(corpus_model, text, ["go to halo"], tmp_path)
    assert r["success"] is False and r["path"] == [] and r["failure_reason"] == "no_station"
    assert "capsules halo and esprit collide" in r["reply"]


def test_world_show_plots_the_derived_station(tmp_path):
    world = tmp_path / "gateway.yaml"
    world.write_text(GATEWAY)
    png = tmp_path / "station.png"
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "world", "show", str(world), "--plot", str(png)],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert png.read_bytes()[:4] == b"\x89PNG"
    bad = tmp_path / "bad.yaml"
    bad.write_text(GATEWAY.replace("  - [halo, ihab]\n", "  - [halo, ihab]\n  - [esprit, ihab]\n"))
    proc = subprocess.run([sys.executable, "-m", "pipeline.cli", "world", "show", str(bad), "--plot",
                           str(tmp_path / "bad.png")], capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert proc.returncode == 2 and "esprit and ihab cannot be flown" in proc.stderr


def test_get_fetches_an_object_from_another_module(corpus_model, tmp_path):
    [r] = _chat(corpus_model, US_SEGMENT, ["get the drill"], tmp_path)
    assert r["symbols"] == ["action(pickup,drill)"] and r["reply_kind"] == "plan"
    assert r["success"] is True and r["path"] == ["leonardo", "unity", "tranquility", "cupola"]
    assert "picked up the drill" in r["reply"]


def test_an_unreachable_fetch_is_explained_and_a_declaration_repairs_it(corpus_model, tmp_path):
    """The camera is in the airlock, which no known hatch reaches: the robot says why and asks
    about the missing connection; declaring it plans, flies and picks the camera up, and the
    saved world keeps both the connection and where the camera is now."""
    saved = tmp_path / "after.yaml"
    ask, declared = _chat(corpus_model, GATEWAY, ["get the camera", "the airlock is connected to the ihab"],
                          tmp_path, "--save-world", str(saved))
    assert ask["symbols"] == ["action(pickup,camera)"]
    assert ask["reply_kind"] == "question" and ask["realizable"] is False and ask["success"] is None
    assert ask["path"] == []
    assert "I cannot pick up the camera: it is in Airlock" in ask["reply"]
    assert "no connection into Airlock from the capsules I can reach (Esprit, Halo, Ihab)" in ask["reply"]
    assert ask["question"] == "Is Ihab connected to Airlock?"
    assert declared["symbols"] == ["connected(airlock,ihab)"]
    assert declared["success"] is True, declared["reply"]
    assert declared["path"] == ["esprit", "halo", "ihab", "airlock"]
    assert "picked up the camera" in declared["reply"]
    from dcg.world import load_world
    after = load_world(saved)
    assert after["camera"].inside == "astrobee" and after["astrobee"].inside == "airlock"
    assert after.is_connected("airlock", "ihab")

# NOVEL world (no capsule name or object type of it occurs in a training world).
# A Russian-segment-like station: Zarya - Zvezda - Poisk, Zarya - Rassvet.
# Invented positions in the ISS analysis frame: front +x, left -y, up -z.
# In Zvezda: a tablet with a wrench to its left (-y), a wrench to its right (+y)
# and a hammer above it (-z). In Rassvet a crate holding a flashlight.
name: novel_russian
frame: {front: +x, left: -y, up: -z}
robot: astrobee
objects:
  - {id: zarya, type: capsule, names: [zarya, functional cargo block], position: [-12.0, 0.0, 4.8]}
  - {id: zvezda, type: capsule, names: [zvezda, service module, zvezda service module], position: [-20.0, 0.0, 4.8]}
  - {id: poisk, type: capsule, names: [poisk, mini research module 2, mini research module two], position: [-20.0, 0.0, 1.5]}
  - {id: rassvet, type: capsule, names: [rassvet, mini research module 1, mini research module one], position: [-12.0, 0.0, 7.5]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: zarya, position: [-12.0, 0.3, 4.8]}
  - {id: tablet, type: tablet, in: zvezda, position: [-20.0, 0.0, 4.8]}
  - {id: wrench_1, type: wrench, in: zvezda, position: [-20.0, -0.6, 4.8]}
  - {id: wrench_2, type: wrench, in: zvezda, position: [-20.0, 0.6, 4.8]}
  - {id: hammer, type: hammer, in: zvezda, position: [-20.0, 0.0, 4.2]}
  - {id: crate, type: crate, in: rassvet, position: [-12.0, 0.0, 7.3]}
  - {id: flashlight, type: flashlight, in: crate, position: [-12.0, 0.0, 7.3]}
connections:
  - [zarya, zvezda]
  - [zvezda, poisk]
  - [zarya, rassvet]

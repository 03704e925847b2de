# NOVEL world: Leonardo, the Quest and Bishop airlocks and BEAM, with partial
# knowledge (only Quest - Leonardo is known to be connected). Invented positions,
# ISS analysis frame: front +x, left -y, up -z. In Leonardo: a multimeter with
# a flashlight in front of it (+x), a flashlight behind it (-x) and a scanner
# below it (+z). In Quest a case; a headset whose place is unknown.
name: novel_airlocks
frame: {front: +x, left: -y, up: -z}
robot: astrobee
objects:
  - {id: leonardo, type: capsule, names: [leonardo, permanent multipurpose module, pmm], position: [-4.5, 3.5, 4.8]}
  - {id: quest, type: capsule, names: [quest, quest airlock, joint airlock], position: [-4.5, -3.0, 4.8]}
  - {id: bishop, type: capsule, names: [bishop, bishop airlock], position: [-7.0, -4.7, 4.8]}
  - {id: beam, type: capsule, names: [beam, bigelow module, bigelow expandable module], position: [-7.5, 0.0, 4.8]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: leonardo, position: [-4.0, 3.5, 4.8]}
  - {id: multimeter, type: multimeter, in: leonardo, position: [-4.5, 3.6, 4.8]}
  - {id: flashlight_1, type: flashlight, in: leonardo, position: [-3.9, 3.6, 4.8]}
  - {id: flashlight_2, type: flashlight, in: leonardo, position: [-5.1, 3.6, 4.8]}
  - {id: scanner, type: scanner, in: leonardo, position: [-4.5, 3.6, 5.4]}
  - {id: case, type: case, in: quest, position: [-4.5, -3.0, 4.8]}
  - {id: headset, type: headset}
connections:
  - [quest, leonardo]

# FREE world (blind held-out split only): a lunar-gateway-like station in the
# REP 103 frame (x front, y left, z up), invented positions. HALO is the hub:
# hatches HALO-I-Hab, HALO-Esprit, I-Hab-airlock are known; Orion is docked
# at HALO but the robot does not know that hatch. In HALO: a tablet with a
# wrench 0.5 m to its left (+y) and a flashlight 0.5 m to its right (-y). In
# I-Hab a second wrench and a crate holding a hammer; a medkit in the
# airlock; a headset whose place the robot does not know.
name: free_gateway
robot: astrobee
objects:
  - {id: halo, type: capsule, names: [halo, habitation and logistics outpost], position: [5.0, 0.0, 0.0]}
  - {id: ihab, type: capsule, names: [ihab, i hab, international habitat], position: [10.0, 0.0, 0.0]}
  - {id: esprit, type: capsule, names: [esprit, esprit module], position: [0.0, 0.0, 0.0]}
  - {id: airlock, type: capsule, names: [airlock, crew and science airlock], position: [10.0, 5.0, 0.0]}
  - {id: orion, type: capsule, names: [orion, orion capsule], position: [5.0, -5.0, 0.0]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: halo, position: [4.5, 0.0, 0.0]}
  - {id: tablet, type: tablet, in: halo, position: [5.5, 0.0, 0.0]}
  - {id: wrench_1, type: wrench, in: halo, position: [5.5, 0.5, 0.0]}
  - {id: flashlight, type: flashlight, in: halo, position: [5.5, -0.5, 0.0]}
  - {id: wrench_2, type: wrench, in: ihab, position: [10.2, 0.3, 0.0]}
  - {id: crate, type: crate, in: ihab, position: [9.7, -0.4, 0.0]}
  - {id: hammer, type: hammer, in: crate, position: [9.7, -0.4, 0.0]}
  - {id: medkit, type: medkit, in: airlock, position: [10.0, 5.3, 0.0]}
  - {id: headset, type: headset}
connections:
  - [halo, ihab]
  - [halo, esprit]
  - [ihab, airlock]

# NOVEL world: a lunar-gateway-like station, Esprit - HALO - I-Hab, in the
# REP 103 frame (x front, y left, z up). Invented positions. In HALO: a tablet
# with a hammer 0.5 m to its left (+y, so also near it) and a wrench above it
# (+z); a second hammer in I-Hab; in Esprit a crate holding a multimeter.
name: novel_gateway
robot: astrobee
objects:
  - {id: esprit, type: capsule, names: [esprit, esprit module], position: [0.0, 0.0, 0.0]}
  - {id: halo, type: capsule, names: [halo, habitation outpost], position: [5.0, 0.0, 0.0]}
  - {id: ihab, type: capsule, names: [ihab, international habitat], position: [10.0, 0.0, 0.0]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: halo, position: [4.5, 0.0, 0.0]}
  - {id: tablet, type: tablet, in: halo, position: [5.5, 0.0, 0.0]}
  - {id: hammer_1, type: hammer, in: halo, position: [5.5, 0.5, 0.0]}
  - {id: wrench, type: wrench, in: halo, position: [5.5, 0.0, 0.6]}
  - {id: hammer_2, type: hammer, in: ihab, position: [10.0, 0.0, 0.0]}
  - {id: crate, type: crate, in: esprit, position: [0.0, 0.5, 0.0]}
  - {id: multimeter, type: multimeter, in: crate, position: [0.0, 0.5, 0.0]}
connections:
  - [esprit, halo]
  - [halo, ihab]

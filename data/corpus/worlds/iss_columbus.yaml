# The full station with Astrobee in Columbus. In Columbus: a laptop with a drill
# to its left (-y), a second drill to its right (+y) and a camera above it (-z).
# A toolbox holding a screwdriver in the US Lab; a bag in Node 3.
# Capsules, aliases and hatches as configs/worlds/iss.yaml. ISS analysis frame
# (+x forward, +y starboard, +z nadir; metres): front is +x, left is -y, up is -z.
name: iss_columbus
frame: {front: +x, left: -y, up: -z}
robot: astrobee
objects:
  - {id: jem, type: capsule, names: [jem, kibo, japanese experiment module], position: [10.93, -7.295, 4.851]}
  - {id: harmony, type: capsule, names: [harmony, node 2, node two], position: [9.914, 0.014, 4.843]}
  - {id: columbus, type: capsule, names: [columbus, european laboratory, european lab], position: [10.925, 4.866, 4.849]}
  - {id: us_lab, type: capsule, names: [us lab, destiny, us laboratory, american laboratory], position: [2.351, 0.02, 4.849]}
  - {id: node1, type: capsule, names: [unity, node 1, node one], position: [-4.881, -0.097, 4.831]}
  - {id: node3, type: capsule, names: [tranquility, node 3, node three], position: [-4.464, -5.027, 4.831]}
  - {id: cupola, type: capsule, names: [cupola], position: [-4.472, -6.715, 6.354]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: columbus, position: [10.3, 4.6, 4.85]}
  - {id: laptop, type: laptop, in: columbus, position: [11.0, 4.6, 4.8]}
  - {id: drill_1, type: drill, in: columbus, position: [11.0, 4.0, 4.8]}
  - {id: drill_2, type: drill, in: columbus, position: [11.0, 5.2, 4.8]}
  - {id: camera, type: camera, in: columbus, position: [11.0, 4.6, 4.3]}
  - {id: toolbox, type: toolbox, in: us_lab, position: [2.0, 0.5, 4.8]}
  - {id: screwdriver, type: screwdriver, in: toolbox, position: [2.0, 0.5, 4.8]}
  - {id: bag, type: bag, in: node3, position: [-4.5, -4.7, 4.8]}
connections:
  - [jem, harmony]
  - [harmony, columbus]
  - [harmony, us_lab]
  - [us_lab, node1]
  - [node1, node3]
  - [node3, cupola]

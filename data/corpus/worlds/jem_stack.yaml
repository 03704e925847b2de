# The full station with Astrobee docked in the JEM. In the JEM: a laptop with a
# camera above it (-z), a second camera below it (+z) and a drill behind it (-x).
# In Harmony a bag holding a screwdriver.
# Capsules, aliases and hatches as configs/worlds/iss.yaml. ISS analysis frame
# (+x forward, +y starboard, +z nadir; metres): front is +x, left is -y, up is -z.
name: jem_stack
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
  - {id: astrobee, type: robot, names: [astrobee, robot], in: jem, position: [9.816, -9.806, 4.293]}
  - {id: laptop, type: laptop, in: jem, position: [11.0, -6.0, 4.8]}
  - {id: camera_1, type: camera, in: jem, position: [11.0, -6.0, 4.2]}
  - {id: camera_2, type: camera, in: jem, position: [11.0, -6.0, 5.4]}
  - {id: drill, type: drill, in: jem, position: [10.4, -6.0, 4.8]}
  - {id: bag, type: bag, in: harmony, position: [11.0, 0.0, 4.8]}
  - {id: screwdriver, type: screwdriver, in: bag, position: [11.0, 0.0, 4.8]}
connections:
  - [jem, harmony]
  - [harmony, columbus]
  - [harmony, us_lab]
  - [us_lab, node1]
  - [node1, node3]
  - [node3, cupola]

# The full station with Astrobee docked in the JEM. In the JEM: a laptop with a
# camera above it (-z), a second camera below it (+z) and a drill behind it (-x).
# In Harmony a bag holding a screwdriver.
# Capsules, aliases and hatches as configs/worlds/iss.yaml. ISS analysis frame
# (+x forward, +y starboard, +z nadir; metres): front is +x, left is -y, up is -z.
name: jem_stack
frame: {front: +x, left: -y, up: -z}
robot: astrobee
objects:
  - {id: jem, type: capsule, names: [jem, kibo, japanese experiment module], position: [10.94, -6.74, 4.85]}
  - {id: harmony, type: capsule, names: [harmony, node 2, node two], position: [10.97, -0.01, 4.84]}
  - {id: columbus, type: capsule, names: [columbus, european laboratory, european lab], position: [10.93, 4.6, 4.85]}
  - {id: us_lab, type: capsule, names: [us lab, destiny, us laboratory, american laboratory], position: [2.48, 0.01, 4.85]}
  - {id: node1, type: capsule, names: [unity, node 1, node one], position: [-4.46, 0.0, 4.85]}
  - {id: node3, type: capsule, names: [tranquility, node 3, node three], position: [-4.46, -4.7, 4.84]}
  - {id: cupola, type: capsule, names: [cupola], position: [-4.46, -6.84, 7.4]}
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

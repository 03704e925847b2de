# The paper's three capsules (JEM - Harmony - Columbus) with Astrobee in Harmony.
# In the JEM: a laptop, one drill to its left (-y), one to its right (+y) and a
# camera in front of it (+x). In Columbus a toolbox holding a screwdriver.
# Capsules, aliases and hatches as configs/worlds/iss.yaml. ISS analysis frame
# (+x forward, +y starboard, +z nadir; metres): front is +x, left is -y, up is -z.
name: jem_two_drills
frame: {front: +x, left: -y, up: -z}
robot: astrobee
objects:
  - {id: jem, type: capsule, names: [jem, kibo, japanese experiment module], position: [10.93, -7.295, 4.851]}
  - {id: harmony, type: capsule, names: [harmony, node 2, node two], position: [9.914, 0.014, 4.843]}
  - {id: columbus, type: capsule, names: [columbus, european laboratory, european lab], position: [10.925, 4.866, 4.849]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: harmony, position: [10.97, -0.5, 4.84]}
  - {id: laptop, type: laptop, in: jem, position: [11.0, -6.0, 4.8]}
  - {id: drill_1, type: drill, in: jem, position: [11.0, -6.6, 4.8]}
  - {id: drill_2, type: drill, in: jem, position: [11.0, -5.4, 4.8]}
  - {id: camera, type: camera, in: jem, position: [11.6, -6.0, 4.8]}
  - {id: toolbox, type: toolbox, in: columbus, position: [10.9, 4.6, 4.8]}
  - {id: screwdriver, type: screwdriver, in: toolbox, position: [10.9, 4.6, 4.8]}
connections:
  - [jem, harmony]
  - [harmony, columbus]

# The full station with Astrobee in the US Lab. In the US Lab: a laptop with one
# camera in front of it (+x) and one behind it (-x), a screwdriver below it (+z),
# and, 1.6 m to its right (+y), a toolbox holding a second screwdriver.
# In Node 1 a bag holding a drill.
# Capsules, aliases and hatches as configs/worlds/iss.yaml. ISS analysis frame
# (+x forward, +y starboard, +z nadir; metres): front is +x, left is -y, up is -z.
name: iss_uslab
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
  - {id: astrobee, type: robot, names: [astrobee, robot], in: us_lab, position: [1.8, -0.5, 4.85]}
  - {id: laptop, type: laptop, in: us_lab, position: [2.5, 0.0, 4.8]}
  - {id: camera_1, type: camera, in: us_lab, position: [3.1, 0.0, 4.8]}
  - {id: camera_2, type: camera, in: us_lab, position: [1.9, 0.0, 4.8]}
  - {id: screwdriver_2, type: screwdriver, in: us_lab, position: [2.5, 0.0, 5.4]}
  - {id: toolbox, type: toolbox, in: us_lab, position: [2.5, 1.6, 4.8]}
  - {id: screwdriver_1, type: screwdriver, in: toolbox, position: [2.5, 1.6, 4.8]}
  - {id: bag, type: bag, in: node1, position: [-4.5, 0.3, 4.8]}
  - {id: drill, type: drill, in: bag, position: [-4.5, 0.3, 4.8]}
connections:
  - [jem, harmony]
  - [harmony, columbus]
  - [harmony, us_lab]
  - [us_lab, node1]
  - [node1, node3]
  - [node3, cupola]

# The seed paper's four-object world for noun phrases and pick-up commands:
# the robot, a laptop, a drill to the laptop's left and a camera to its right.
# No capsules: spatial relations only (REP 103 frame: x front, y left, z up).
name: paper_table
robot: astrobee
objects:
  - {id: astrobee, type: robot, names: [astrobee, robot], position: [0.0, 0.0, 0.0]}
  - {id: laptop, type: laptop, position: [1.0, 0.0, 0.0]}
  - {id: drill, type: drill, position: [1.0, 0.6, 0.0]}
  - {id: camera, type: camera, position: [1.0, -0.6, 0.0]}

# A table without capsules (REP 103 frame: x front, y left, z up): a laptop with
# a drill 0.6 m to its left (+y), right (-y), front (+x) and back (-x), a
# camera 0.5 m above it (+z) and a second camera 0.5 m below it (-z).
name: table_four_drills
robot: astrobee
objects:
  - {id: astrobee, type: robot, names: [astrobee, robot], position: [0.0, 0.0, 0.0]}
  - {id: laptop, type: laptop, position: [1.2, 0.0, 0.0]}
  - {id: drill_1, type: drill, position: [1.2, 0.6, 0.0]}
  - {id: drill_2, type: drill, position: [1.2, -0.6, 0.0]}
  - {id: drill_3, type: drill, position: [1.8, 0.0, 0.0]}
  - {id: drill_4, type: drill, position: [0.6, 0.0, 0.0]}
  - {id: camera_1, type: camera, position: [1.2, 0.0, 0.5]}
  - {id: camera_2, type: camera, position: [1.2, 0.0, -0.5]}

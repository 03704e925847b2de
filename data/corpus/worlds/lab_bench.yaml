# A work bench without capsules (REP 103 frame: x front, y left, z up).
# A laptop; a screwdriver 0.6 m to its left (+y); 1.5 m to its right (-y) a
# toolbox holding a second screwdriver; a drill 0.5 m above it (+z); a bag
# holding a camera behind and left of the robot.
name: lab_bench
robot: astrobee
objects:
  - {id: astrobee, type: robot, names: [astrobee, robot], position: [0.0, 0.0, 0.0]}
  - {id: laptop, type: laptop, position: [1.0, 0.0, 0.0]}
  - {id: screwdriver_2, type: screwdriver, position: [1.0, 0.6, 0.0]}
  - {id: toolbox, type: toolbox, position: [1.0, -1.5, 0.0]}
  - {id: screwdriver_1, type: screwdriver, in: toolbox, position: [1.0, -1.5, 0.0]}
  - {id: drill, type: drill, position: [1.0, 0.0, 0.5]}
  - {id: bag, type: bag, position: [0.5, 1.8, 0.0]}
  - {id: camera, type: camera, in: bag, position: [0.5, 1.8, 0.0]}

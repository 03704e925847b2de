# The seed paper's world with partial knowledge: JEM, Harmony and Columbus
# exist, but the robot does not know Harmony is connected to Columbus;
# Astrobee in the JEM near its dock; a laptop with a drill to its left and a
# camera to its right.
# Positions: ISS analysis frame of the Astrobee simulator (+x forward,
# +y starboard, +z nadir; metres), so "left" is -y and "up" is -z.
# Capsule positions are the volume centroids of the modules' keep-in boxes
# (configs/station/iss.yaml, the simulator's geometry); the robot starts
# docked in JEM berth 1 (astrobee/launch/sim.launch).
name: paper_partial
frame: {front: +x, left: -y, up: -z}
robot: astrobee
objects:
  - {id: jem, type: capsule, names: [jem, kibo, japanese experiment module], position: [10.93, -7.295, 4.851]}
  - {id: harmony, type: capsule, names: [harmony, node 2, node two], position: [9.914, 0.014, 4.843]}
  - {id: columbus, type: capsule, names: [columbus, european laboratory, european lab], position: [10.925, 4.866, 4.849]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: jem, position: [9.816, -9.806, 4.293]}
  - {id: laptop, type: laptop, in: jem, position: [11.0, -6.0, 4.8]}
  - {id: drill, type: drill, in: jem, position: [11.0, -6.6, 4.8]}
  - {id: camera, type: camera, in: jem, position: [11.0, -5.4, 4.8]}
connections:
  - [jem, harmony]

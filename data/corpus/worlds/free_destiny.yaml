# FREE world (blind held-out split only): the ISS with the US-segment modules
# named by their own names (destiny, unity, tranquility), Astrobee in Unity.
# ISS analysis frame (+x forward, +y starboard, +z nadir): front +x, left -y,
# up -z. Positions as configs/worlds/iss.yaml. In Destiny: a laptop with one
# drill to its left (-y) and one to its right (+y), a camera above it (-z).
# In Unity a bag holding a screwdriver; a toolbox in Tranquility; a wrench in
# the Cupola; a tablet whose place the robot does not know.
name: free_destiny
frame: {front: +x, left: -y, up: -z}
robot: astrobee
objects:
  - {id: jem, type: capsule, names: [jem, kibo, japanese experiment module], position: [10.93, -7.295, 4.851]}
  - {id: harmony, type: capsule, names: [harmony, node 2, node two], position: [9.914, 0.014, 4.843]}
  - {id: columbus, type: capsule, names: [columbus, european laboratory, european lab], position: [10.925, 4.866, 4.849]}
  - {id: destiny, type: capsule, names: [destiny, us lab, us laboratory, american laboratory], position: [2.351, 0.02, 4.849]}
  - {id: unity, type: capsule, names: [unity, node 1, node one], position: [-4.881, -0.097, 4.831]}
  - {id: tranquility, type: capsule, names: [tranquility, node 3, node three], position: [-4.464, -5.027, 4.831]}
  - {id: cupola, type: capsule, names: [cupola], position: [-4.472, -6.715, 6.354]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: unity, position: [-4.9, -0.1, 4.8]}
  - {id: laptop, type: laptop, in: destiny, position: [2.4, 0.0, 4.8]}
  - {id: drill_1, type: drill, in: destiny, position: [2.4, -0.6, 4.8]}
  - {id: drill_2, type: drill, in: destiny, position: [2.4, 0.6, 4.8]}
  - {id: camera, type: camera, in: destiny, position: [2.4, 0.0, 4.2]}
  - {id: bag, type: bag, in: unity, position: [-4.6, 0.4, 4.8]}
  - {id: screwdriver, type: screwdriver, in: bag, position: [-4.6, 0.4, 4.8]}
  - {id: toolbox, type: toolbox, in: tranquility, position: [-4.4, -4.6, 4.8]}
  - {id: wrench, type: wrench, in: cupola, position: [-4.5, -6.6, 6.2]}
  - {id: tablet, type: tablet}
connections:
  - [jem, harmony]
  - [harmony, columbus]
  - [harmony, destiny]
  - [destiny, unity]
  - [unity, tranquility]
  - [tranquility, cupola]

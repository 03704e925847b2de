# Training world: a Tiangong-like station in the REP 103 frame (x front,
# y left, z up), invented positions. Tianhe is the core module; Wentian and
# Mengtian are the lab modules at its sides, Shenzhou is a docked crew ship.
# Known hatches: Tianhe-Wentian, Tianhe-Mengtian, Tianhe-Shenzhou. Astrobee in
# Tianhe. In Wentian: a laptop with a scanner 0.5 m to its left (+y) and a
# second scanner 0.5 m to its right (-y). In Mengtian a locker holding a
# multimeter; a headset in Shenzhou; a cable whose place is not known.
name: train_tiangong
robot: astrobee
objects:
  - {id: tianhe, type: capsule, names: [tianhe, tianhe core module, core module], position: [0.0, 0.0, 0.0]}
  - {id: wentian, type: capsule, names: [wentian, wentian lab, wentian laboratory], position: [0.0, 6.0, 0.0]}
  - {id: mengtian, type: capsule, names: [mengtian, mengtian lab, mengtian laboratory], position: [0.0, -6.0, 0.0]}
  - {id: shenzhou, type: capsule, names: [shenzhou, shenzhou capsule, crew ship], position: [6.0, 0.0, 0.0]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: tianhe, position: [0.3, 0.0, 0.0]}
  - {id: laptop, type: laptop, in: wentian, position: [0.0, 6.0, 0.0]}
  - {id: scanner_1, type: scanner, in: wentian, position: [0.0, 6.5, 0.0]}
  - {id: scanner_2, type: scanner, in: wentian, position: [0.0, 5.5, 0.0]}
  - {id: locker, type: locker, in: mengtian, position: [0.4, -6.0, 0.0]}
  - {id: multimeter, type: multimeter, in: locker, position: [0.4, -6.0, 0.0]}
  - {id: headset, type: headset, in: shenzhou, position: [6.0, 0.3, 0.0]}
  - {id: cable, type: cable}
connections:
  - [tianhe, wentian]
  - [tianhe, mengtian]
  - [tianhe, shenzhou]

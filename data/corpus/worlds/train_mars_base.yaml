# Training world: a surface habitat in the REP 103 frame (x front, y left,
# z up), invented positions. Modules: the habitat, the greenhouse, the
# workshop, the medical bay and the rover garage. Known hatches:
# habitat-greenhouse, habitat-workshop, workshop-garage; the medical bay's
# hatch (to the habitat) is not known. Astrobee in the workshop. In the
# workshop: a toolbox with a battery 0.5 m to its left (+y), a tablet 0.5 m
# above it (+z) and a second battery in the toolbox. A sample box in the
# greenhouse holding a trowel; a first aid kit in the medical bay; a radio
# whose place is not known.
name: train_mars_base
robot: astrobee
objects:
  - {id: habitat, type: capsule, names: [habitat, hab, habitat module, living quarters], position: [0.0, 0.0, 0.0]}
  - {id: greenhouse, type: capsule, names: [greenhouse, greenhouse module, grow room], position: [8.0, 0.0, 0.0]}
  - {id: workshop, type: capsule, names: [workshop, workshop module, machine shop], position: [0.0, 8.0, 0.0]}
  - {id: medbay, type: capsule, names: [medical bay, med bay, medbay, sick bay], position: [-8.0, 0.0, 0.0]}
  - {id: garage, type: capsule, names: [garage, rover garage, rover bay], position: [0.0, 16.0, 0.0]}
  - {id: astrobee, type: robot, names: [astrobee, robot], in: workshop, position: [0.0, 7.5, 0.0]}
  - {id: toolbox, type: toolbox, in: workshop, position: [0.5, 8.0, 0.0]}
  - {id: battery_1, type: battery, in: workshop, position: [0.5, 8.5, 0.0]}
  - {id: tablet, type: tablet, in: workshop, position: [0.5, 8.0, 0.5]}
  - {id: battery_2, type: battery, in: toolbox, position: [0.5, 8.0, 0.0]}
  - {id: sample_box, type: box, names: [sample box, sample container], in: greenhouse, position: [8.0, 0.5, 0.0]}
  - {id: trowel, type: trowel, in: sample_box, position: [8.0, 0.5, 0.0]}
  - {id: first_aid_kit, type: first_aid_kit, names: [first aid kit, medkit, med kit], in: medbay, position: [-8.0, 0.4, 0.0]}
  - {id: radio, type: radio}
connections:
  - [habitat, greenhouse]
  - [habitat, workshop]
  - [workshop, garage]

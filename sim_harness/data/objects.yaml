# Object library. Units: m, kg. Frame O: centroid, z_O along the object's height.
# Default placing frame O': the bottom face (z = -height/2), z_O' = +z_O (pointing into the object).
# The gripper squeezes the object across its y_O dimension (boxes: give it the thin side).
# material: how a face presses on the pads (sim_harness/data/materials.yaml).
objects:
  # training primitives of the paper (3D-printed PLA)
  - {name: cylinder, set: train, shape: cylinder, radius: 0.0225, height: 0.15, mass: 0.10, friction: 1.0, material: pla}
  - {name: cuboid, set: train, shape: box, size: [0.05, 0.05, 0.19], mass: 0.16, friction: 1.0, material: pla}
  # the paper's seven unseen household objects, as shapes of realistic size, mass and material
  - {name: pringles, set: unseen, shape: cylinder, radius: 0.0375, height: 0.23, mass: 0.20, friction: 0.8, material: cardboard}
  - {name: glue_bottle, set: unseen, shape: cylinder, radius: 0.018, height: 0.13, mass: 0.08, friction: 0.9, material: plastic}
  - {name: tabasco, set: unseen, shape: box, size: [0.035, 0.035, 0.11], mass: 0.09, friction: 0.8, material: glass}
  - {name: mallow_pop, set: unseen, shape: box, size: [0.06, 0.045, 0.14], mass: 0.06, friction: 0.9, material: cardboard}
  - {name: cheez_it, set: unseen, shape: box, size: [0.16, 0.06, 0.21], mass: 0.30, friction: 0.8, material: cardboard}
  - {name: shampoo, set: unseen, shape: box, size: [0.08, 0.045, 0.19], mass: 0.25, friction: 0.7, material: plastic}
  - {name: lipstick, set: unseen, shape: cylinder, radius: 0.011, height: 0.08, mass: 0.03, friction: 0.9, grip_force: 8.0, material: metal}

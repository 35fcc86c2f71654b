# Physics of the object to grasp (the mesh gives its shape; these give the rest).
mass: 0.25                        # kg; null = density x mesh volume
density: 500.0                    # kg/m^3, used only when mass is null
lateral_friction: 0.8             # Coulomb friction coefficient (bullet multiplies it with the other body's)
spinning_friction: 0.003          # torsional friction (resists rotating about the contact normal)
rolling_friction: 0.0001          # rolling resistance (keeps a cylinder from rolling forever)
restitution: 0.0                  # bounciness

# Table the object stands on.
table_friction: 0.6               # lateral friction of the table top
table_size: [1.0, 1.0, 0.05]      # m, x/y/z size of the table box (its top is the table plane)

# Convex decomposition of non-convex meshes for the dynamics (pybullet's V-HACD), cached by
# mesh sha256 in a `.grasptool-cache/` folder next to the mesh. Convex meshes are used as they are.
decomposition:
  method: vhacd                   # vhacd (pybullet's V-HACD) | coacd (CoACD, pip package coacd)
  resolution: 1000000             # voxels. Measured on a 25 mm-hole ring: 1e6 -> 7 parts, hole kept to 21.5 mm
                                  # radius, 18 s once (cached); 1e5 -> 4 parts, hole shrunk to 16 mm, 1.7 s
  concavity: 0.0025               # max allowed concavity of a part (smaller = more parts)
  max_hulls_vertices: 64          # vertices per convex part

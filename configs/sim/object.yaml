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

# Convex decomposition of non-convex meshes for the dynamics, cached by mesh sha256, scale, method and
# parameters in a `.grasptool-cache/` folder next to the mesh. Convex meshes are used as they are.
# The grasp planners check the true mesh and pybullet the parts, so a part bulging outside the surface
# is a collision no planner saw. On the 19 non-convex corpus meshes (results/tables/decomposition.md):
# CoACD at 0.03 leaves the surface by 4.1 mm at most (median 1.4 mm, 349 parts, 126 s once in all);
# V-HACD at 1e6 voxels by up to 14.2 mm (median 4.0 mm; 10.9 mm on the milk carton, 9.8 mm on the spray
# bottle; 215 parts, 280 s); CoACD at 0.05 by up to 6.0 mm.
decomposition:
  method: coacd                   # coacd (CoACD, collision-aware) | vhacd (pybullet's V-HACD)
  # CoACD
  threshold: 0.03                 # max concavity of a part, relative to the mesh size (smaller = more parts)
  preprocess_resolution: 50       # remeshing voxels, used only when the mesh is not a closed manifold
  sample_resolution: 2000         # surface samples for the concavity measure
  mcts_iterations: 150            # search effort for each cut
  seed: 0                         # CoACD's random search: same seed, same parts
  # A trial costs its contact points (solver rows), not its parts: re-running the 288 full-protocol
  # evaluation trials of the vase, teddy bear and wine glass (same grasps and poses; CPU time / a
  # convex-box trial in the same run, bench/bench_sim.py --corpus), a held trial took about
  # 0.38 s + 0.055 s per contact point held, and the mean trial moved by -13 % to +5 % with a part cap
  # of 64/48/32/24 while the vase's parts left its surface by 5.1/7.3/10.5/13.4 mm instead of 3.3
  # (at 64, 6 of the 86 vase grasps no longer held).
  # A vertex cap of 32 or 16 did not speed the trials up and left 13-35 % of the teddy bear and the
  # wine glass uncovered (55 instead of 93 teddy-bear grasps held). So neither is set
  # (docs/execute.md, Convex decomposition).
  max_convex_hull: -1             # part cap: CoACD merges its parts down to this many; -1 = no cap
  max_ch_vertex: null             # vertices per part: CoACD decimates each hull to this many; null = as cut
  # V-HACD
  resolution: 1000000             # voxels. Measured on a 25 mm-hole ring: 1e6 -> 7 parts, hole kept to 21.5 mm
                                  # radius, 18 s once (cached); 1e5 -> 4 parts, hole shrunk to 16 mm, 1.7 s
  concavity: 0.0025               # max allowed concavity of a part (smaller = more parts)
  max_hulls_vertices: 64          # vertices per convex part

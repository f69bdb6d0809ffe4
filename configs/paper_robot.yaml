# The 6-DOF robot of Cheng et al., "Dynamic Modeling Method of Multibody System of 6-DOF
# Robot Based on Screw Theory", Machines 10(7):499, 2022 (Section 6, Table 1).
# Homogeneous steel cylinders: mass and inertia are derived from length, radius, density.
# The rest posture "ready" is OUR choice (the paper's Figure 1 is not in its text; SPEC §7):
# B1 and B2 stand vertical (e1 -> world +z, e2 -> world +y), B3..B6 lie along world +x.
name: cheng2022-6dof
gravity: [0, 0, -9.80665]
bodies:
  - {name: B1, length: 1.045, radius: 0.5, density: 7801}
  - {name: B2, length: 1.245, radius: 0.3, density: 7801}
  - {name: B3, length: 1.21,  radius: 0.2, density: 7801}
  - {name: B4, length: 0.315, radius: 0.2, density: 7801}
  - {name: B5, length: 0.29,  radius: 0.2, density: 7801}
  - {name: B6, length: 0.3,   radius: 0.3, density: 7801}
joints:
  - {name: O1, parent: ground, child: B1, axis: [0, 0, 1], child_axis: [1, 0, 0]}  # base yaw
  - {name: O2, parent: B1, child: B2, axis: [0, 1, 0], child_axis: [0, 1, 0]}      # pitch
  - {name: O3, parent: B2, child: B3, axis: [0, 1, 0], child_axis: [0, 1, 0]}      # pitch
  - {name: O4, parent: B3, child: B4, axis: [1, 0, 0], child_axis: [1, 0, 0]}      # roll
  - {name: O5, parent: B4, child: B5, axis: [0, 1, 0], child_axis: [0, 1, 0]}      # pitch
  - {name: O6, parent: B5, child: B6, axis: [1, 0, 0], child_axis: [1, 0, 0]}      # roll
rest_pose:
  B1: [0.7071067811865476, 0, -0.7071067811865476, 0]
  B2: [0.7071067811865476, 0, -0.7071067811865476, 0]
  B3: [1, 0, 0, 0]
  B4: [1, 0, 0, 0]
  B5: [1, 0, 0, 0]
  B6: [1, 0, 0, 0]
data:
  time: time
  units: {length: m, angle: rad, force: N, moment: N*m}

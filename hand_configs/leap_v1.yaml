# LEAP Hand v1 (right hand), the base from which every GET-Zero variant is built.
#
# Kinematics (joint origins, axes, limits, link frames) are the LEAP v1 URDF as refactored by GET-Zero
# (joints named by their Dynamixel motor id). Masses are the URDF's; centres of mass and principal
# inertias are the physically consistent ones of MuJoCo Menagerie's leap_hand (the URDF puts every
# centre of mass at the joint). Geometry is primitives only, sized to the real links, so that the
# package ships no meshes and contact stays cheap: boxes for the printed parts, capsules for the soft tips.
# All positions are in the link's own frame, metres; quat is (w, x, y, z).

name: leap_v1
base_link: palm_lower
joint_axis: [0.0, 0.0, -1.0]
joint_effort: 0.95        # N m, URDF value (the simulator applies its own torque limit)
joint_velocity: 8.48      # rad/s

# Kinds of link. A link's name is its kind plus the finger's suffix ("dip_2" = middle-finger dip).
# geoms marked distal sit at the far end of the link and move out when the link is extended;
# `spacer` fills the gap of an extended (1.5 cm longer) link.
link_kinds:
  palm_lower:
    mass: 0.237
    com: [-0.049542, -0.042914, -0.010227]
    inertia_quat: [0.565586, 0.427629, -0.574956, 0.408254]
    inertia_diag: [0.000407345, 0.000304759, 0.000180736]
    rgba: [0.604, 0.149, 0.149, 1.0]
    geoms:
      - {type: box, size: [0.011, 0.013, 0.017], pos: [-0.009, 0.008, -0.011]}
      - {type: box, size: [0.011, 0.013, 0.017], pos: [-0.009, -0.037, -0.011]}
      - {type: box, size: [0.011, 0.013, 0.017], pos: [-0.009, -0.082, -0.011]}
      - {type: box, size: [0.029, 0.010, 0.023], pos: [-0.066, -0.078, -0.0115], quat: [0.989016, 0.0, 0.0, -0.147806]}
      - {type: box, size: [0.010, 0.060, 0.015], pos: [-0.030, -0.035, -0.003]}
      - {type: box, size: [0.005, 0.060, 0.010], pos: [-0.032, -0.035, -0.024], quat: [0.923956, 0.0, 0.382499, 0.0]}
      - {type: box, size: [0.012, 0.058, 0.023], pos: [-0.048, -0.033, -0.0115]}
      - {type: box, size: [0.022, 0.026, 0.023], pos: [-0.078, -0.053, -0.0115]}
      - {type: box, size: [0.002, 0.018, 0.017], pos: [-0.098, -0.009, -0.006]}
      - {type: box, size: [0.022, 0.028, 0.002], pos: [-0.078, -0.003, 0.010]}
  mcp_joint:
    mass: 0.044
    com: [-0.022516, 0.033882, 0.016359]
    inertia_quat: [0.388092, 0.677951, -0.247713, 0.573067]
    inertia_diag: [1.74972e-05, 1.61504e-05, 7.21342e-06]
    rgba: [0.15, 0.15, 0.15, 1.0]
    extension_direction: [0.0, 1.0, 0.0]
    geoms:
      - {type: box, size: [0.010, 0.003, 0.017], pos: [0.0, 0.018, 0.0147]}
      - {type: box, size: [0.014, 0.020, 0.010], pos: [-0.027, 0.042, 0.015], distal: true}
      - {type: box, size: [0.017, 0.003, 0.010], pos: [-0.0262, 0.020, 0.0146]}
      - {type: box, size: [0.010, 0.012, 0.004], pos: [-0.0295, 0.035, 0.029], distal: true}
      - {type: box, size: [0.007, 0.010, 0.002], pos: [0.0, 0.005, 0.030]}
      - {type: box, size: [0.007, 0.010, 0.002], pos: [0.0, 0.005, -0.001]}
    spacer: {type: box, size: [0.008, 0.0075, 0.008], pos: [-0.027, 0.030, 0.015]}
  pip:
    mass: 0.032
    com: [0.0075, -0.0002, -0.011]
    inertia_quat: [0.0, 0.707107, 0.0, 0.707107]
    inertia_diag: [4.8853e-06, 4.3733e-06, 3.0933e-06]
    rgba: [0.749, 0.749, 0.749, 1.0]
    geoms:
      - {type: box, size: [0.017, 0.013, 0.011], pos: [0.0075, -0.0002, -0.011]}
  dip:
    mass: 0.037
    com: [0.0054215, -0.029148, 0.015]
    inertia_quat: [0.687228, 0.687228, 0.166487, 0.166487]
    inertia_diag: [8.28004e-06, 8.1598e-06, 5.39516e-06]
    rgba: [0.15, 0.15, 0.15, 1.0]
    extension_direction: [0.0, -1.0, 0.0]
    geoms:
      - {type: box, size: [0.008, 0.003, 0.013], pos: [0.0, -0.020, 0.015]}
      - {type: box, size: [0.010, 0.002, 0.017], pos: [0.0, -0.016, 0.015]}
      - {type: box, size: [0.007, 0.010, 0.002], pos: [0.0, -0.0045, 0.030]}
      - {type: box, size: [0.007, 0.010, 0.002], pos: [0.0, -0.0045, 0.0]}
      - {type: box, size: [0.017, 0.011, 0.013], pos: [0.0075, -0.035, 0.015], distal: true}
    spacer: {type: box, size: [0.008, 0.008, 0.011], pos: [0.0, -0.031, 0.015]}
  fingertip:
    mass: 0.016
    com: [-0.0008794, -0.027019, 0.014594]
    inertia_quat: [0.702905, 0.710643, -0.0212937, -0.0214203]
    inertia_diag: [3.71863e-06, 3.02396e-06, 1.6518e-06]
    rgba: [0.15, 0.15, 0.15, 1.0]
    extension_direction: [0.0, -1.0, 0.0]
    geoms:
      - {type: box, size: [0.010, 0.003, 0.015], pos: [0.0, -0.017, 0.015]}
      - {type: box, size: [0.007, 0.011, 0.002], pos: [0.0, -0.006, 0.030]}
      - {type: box, size: [0.007, 0.011, 0.002], pos: [0.0, -0.006, -0.001]}
      - {type: capsule, fromto: [0.0, -0.024, 0.0145, 0.0, -0.038, 0.0145], size: [0.012], distal: true, tip: true}
    spacer: {type: box, size: [0.010, 0.008, 0.011], pos: [0.0, -0.027, 0.0145]}
  pip_4:
    mass: 0.032
    com: [-0.0075, -0.0002, -0.011]
    inertia_quat: [0.0, 0.707107, 0.0, 0.707107]
    inertia_diag: [4.8853e-06, 4.3733e-06, 3.0933e-06]
    rgba: [0.749, 0.749, 0.749, 1.0]
    geoms:
      - {type: box, size: [0.017, 0.013, 0.011], pos: [-0.0075, -0.0002, -0.011]}
  thumb_pip:
    mass: 0.003
    com: [0.0, 0.0, -0.0070806]
    inertia_quat: [0.707107, 0.707107, 0.0, 0.0]
    inertia_diag: [6.1932e-07, 5.351e-07, 2.1516e-07]
    rgba: [0.15, 0.15, 0.15, 1.0]
    geoms:
      - {type: box, size: [0.009, 0.0165, 0.002], pos: [0.0, 0.0, -0.0015]}
      - {type: box, size: [0.007, 0.002, 0.010], pos: [0.0, -0.015, -0.013]}
      - {type: box, size: [0.007, 0.002, 0.010], pos: [0.0, 0.015, -0.013]}
  thumb_dip:
    mass: 0.038
    com: [-0.0020593, 0.015912, -0.013733]
    inertia_quat: [0.698518, 0.697382, -0.104933, 0.121324]
    inertia_diag: [9.87104e-06, 9.32653e-06, 4.36203e-06]
    rgba: [0.15, 0.15, 0.15, 1.0]
    extension_direction: [0.0, 1.0, 0.0]
    geoms:
      - {type: box, size: [0.010, 0.020, 0.012], pos: [0.0, 0.0105, -0.014]}
      - {type: box, size: [0.010, 0.002, 0.016], pos: [0.0, 0.031, -0.015]}
      - {type: box, size: [0.007, 0.010, 0.002], pos: [0.0, 0.042, 0.001], distal: true}
      - {type: box, size: [0.007, 0.010, 0.002], pos: [0.0, 0.042, -0.029], distal: true}
      - {type: box, size: [0.005, 0.012, 0.009], pos: [-0.0135, 0.0175, -0.011656]}
    spacer: {type: box, size: [0.009, 0.0075, 0.012], pos: [0.0, 0.040, -0.014]}
  thumb_fingertip:
    mass: 0.049
    com: [0.00096191, -0.024203, -0.014419]
    inertia_quat: [0.35287, 0.311272, -0.632839, 0.614904]
    inertia_diag: [2.08591e-05, 2.0402e-05, 4.71335e-06]
    rgba: [0.15, 0.15, 0.15, 1.0]
    extension_direction: [0.0, -1.0, 0.0]
    geoms:
      - {type: box, size: [0.010, 0.018, 0.012], pos: [0.0, -0.0085, -0.015]}
      - {type: box, size: [0.010, 0.002, 0.015], pos: [0.0, -0.029, -0.014]}
      - {type: box, size: [0.004, 0.012, 0.009], pos: [0.015, -0.0175, -0.0115]}
      - {type: capsule, fromto: [0.0, -0.036, -0.0145, 0.0, -0.050, -0.0145], size: [0.012], distal: true, tip: true}
    spacer: {type: box, size: [0.010, 0.008, 0.011], pos: [0.0, -0.038, -0.0145]}

extension_length: 0.015
extended_rgba: [0.878, 0.467, 0.0, 1.0]   # GET-Zero colours the longer printed parts orange
tip_rgba: [0.95, 0.95, 0.95, 1.0]

# Fingers in the original simulator's depth-first order (index, thumb, middle, ring), which the
# ET+DFS baseline uses. `joints` are the motor ids of the full chain, proximal first.
fingers:
  index:  {chain: main,  suffix: "",   joints: ["1", "0", "2", "3"]}
  thumb:  {chain: thumb, suffix: "",   joints: ["12", "13", "14", "15"]}
  middle: {chain: main,  suffix: "_2", joints: ["5", "4", "6", "7"]}
  ring:   {chain: main,  suffix: "_3", joints: ["9", "8", "10", "11"]}

# Joints of the full hand: parent/child are link kinds within the finger (suffix added per finger).
joints:
  "1":  {parent: palm_lower, child: mcp_joint, xyz: [-0.0070952496528625457958, 0.023057756134899472233, -0.01872240357846021927], rpy: [1.5707963267948950037, 1.5707963267948945596, 0.0], lower: -0.314, upper: 2.23}
  "0":  {parent: mcp_joint, child: pip, xyz: [-0.012200000000000007713, 0.038099999999999994982, 0.014500000000000000736], rpy: [-1.570796326794896558, -1.0065212660796336576e-15, 1.5707963267948943376], lower: -1.047, upper: 1.047}
  "2":  {parent: pip, child: dip, xyz: [0.01499999999999996822, 0.014299999999999904801, -0.012999999999999824196], rpy: [1.5707963267948958919, -1.570796326794896336, 0.0], lower: -0.506, upper: 1.885}
  "3":  {parent: dip, child: fingertip, xyz: [-4.0880582495572692636e-09, -0.036100004210367367397, 0.00020000000000007858714], rpy: [4.5935029425113685044e-17, -2.8730071914463794583e-16, 4.4395481053923607589e-32], lower: -0.366, upper: 2.042}
  "5":  {parent: palm_lower, child: mcp_joint, xyz: [-0.0070952496528625457958, -0.022392243865100525113, -0.01872240357846021927], rpy: [1.5707963267948950037, 1.5707963267948945596, 0.0], lower: -0.314, upper: 2.23}
  "4":  {parent: mcp_joint, child: pip, xyz: [-0.012200000000000007713, 0.038099999999999994982, 0.014500000000000000736], rpy: [-1.570796326794896558, -1.0065212660796336576e-15, 1.5707963267948943376], lower: -1.047, upper: 1.047}
  "6":  {parent: pip, child: dip, xyz: [0.01499999999999996822, 0.014299999999999904801, -0.012999999999999824196], rpy: [1.5707963267948958919, -1.570796326794896336, 0.0], lower: -0.506, upper: 1.885}
  "7":  {parent: dip, child: fingertip, xyz: [-4.0880582495572692636e-09, -0.036100004210367367397, 0.00020000000000007858714], rpy: [4.5935029425113685044e-17, -2.8730071914463794583e-16, 4.4395481053923607589e-32], lower: -0.366, upper: 2.042}
  "9":  {parent: palm_lower, child: mcp_joint, xyz: [-0.0070952496528625457958, -0.067842243865100515521, -0.01872240357846021927], rpy: [1.5707963267948950037, 1.5707963267948945596, 0.0], lower: -0.314, upper: 2.23}
  "8":  {parent: mcp_joint, child: pip, xyz: [-0.012200000000000007713, 0.038099999999999994982, 0.014500000000000000736], rpy: [-1.570796326794896558, -1.0065212660796336576e-15, 1.5707963267948943376], lower: -1.047, upper: 1.047}
  "10": {parent: pip, child: dip, xyz: [0.01499999999999996822, 0.014299999999999904801, -0.012999999999999824196], rpy: [1.5707963267948958919, -1.570796326794896336, 0.0], lower: -0.506, upper: 1.885}
  "11": {parent: dip, child: fingertip, xyz: [-4.0880582495572692636e-09, -0.036100004210367367397, 0.00020000000000007858714], rpy: [4.5935029425113685044e-17, -2.8730071914463794583e-16, 4.4395481053923607589e-32], lower: -0.366, upper: 2.042}
  "12": {parent: palm_lower, child: pip_4, xyz: [-0.069395249652862533996, -0.0012422438651005258004, -0.021622403578460215601], rpy: [-8.2381766464939424156e-17, 1.5707963267948956698, 0.0], lower: -0.349, upper: 2.094}
  "13": {parent: pip_4, child: thumb_pip, xyz: [-2.7755575615628913511e-17, 0.014300000000000005415, -0.013000000000000011546], rpy: [1.5707963267948958919, -1.570796326794896336, 0.0], lower: -0.47, upper: 2.443}
  "14": {parent: thumb_pip, child: thumb_dip, xyz: [0.0, 0.014499999999999966041, -0.017000000000000053263], rpy: [-1.570796326794896558, 1.6050198443300131245e-46, -1.9721522630516624601e-31], lower: -1.20, upper: 1.90}
  "15": {parent: thumb_dip, child: thumb_fingertip, xyz: [-1.249000902703301108e-16, 0.046599999999999863753, 0.00019999999999997710581], rpy: [1.5063958491491781023e-44, 5.4234187233935260503e-31, 3.141592653589793116], lower: -1.34, upper: 1.88}

# GET-Zero's graph variants: the link sequences a finger may keep after the palm.
# Removing links joins a parent and a child the full hand never joins; such a joint keeps the
# origin xyz and limits of the original joint leaving the parent link, with these origin rpy.
chains:
  main:
    - [mcp_joint, pip, dip, fingertip]
    - [mcp_joint, pip, fingertip]
    - [dip, fingertip]
    - [fingertip]
    - []
  thumb:
    - [pip_4, thumb_pip, thumb_dip, thumb_fingertip]
    - [pip_4, thumb_pip, thumb_fingertip]
bridge_rpy:
  pip/fingertip: [1.5707963267948958919, -1.570796326794896336, 0.0]
  palm_lower/dip: [1.5707963267948950037, -1.5707963267948945596, 0.0]
  palm_lower/fingertip: [1.5707963267948950037, -1.5707963267948945596, 0.0]
  thumb_pip/thumb_fingertip: [-1.570796326794896558, 3.14, -1.9721522630516624601e-31]
# The joint thumb_pip -> thumb_fingertip is driven by motor 15 (joint 14 is the one removed).
bridge_name:
  thumb_pip/thumb_fingertip: "15"

# Links that GET-Zero prints 1.5 cm longer (`<link>_long`). Extending a link moves the origin of the
# joint leaving it by `extension_length` along the link kind's `extension_direction`; a fingertip
# has no joint after it, so its extension changes geometry only.
extendable: [mcp_joint, dip, fingertip, thumb_dip, thumb_fingertip]

# Side (abduction) joints: the rest flex the fingers. The real LEAP API runs them at 0.75x gains.
side_joints: ["0", "4", "8"]

# Canonical in-palm cube grasp by motor id (rad), the centre of the grasp-cache search (noise is added).
# GET-Zero's LEAP canonical pose, read in this description's joint conventions, does not hold the
# cube between the fingertips (the fingers splay past it); this pose, from an FK search on the same
# kinematics, curls the fingers around a 7.5 cm cube resting on the palm. Removed joints drop out.
grasp_pose: {"1": 0.3, "0": 0.0, "2": 1.58, "3": 0.71, "5": 0.3, "4": 0.0, "6": 1.58, "7": 0.71,
             "9": 0.3, "8": 0.0, "10": 1.58, "11": 0.71, "12": 0.057, "13": 1.073, "14": 1.228, "15": 1.35}
# The 3-joint thumb (thumb_dip removed, motor 15 at joint 14's place) replaces the thumb's entries.
# With the whole thumb's angles (its base, motor 12, at 0.06 rad) the grasps hold 2.3 fingertips on the
# cube and leave motor 15 0.2 rad of flexion; this pose, from a grid search on hand 124's grasp cache,
# turns the base to 1.1 rad: 2.65 fingertips on the cube, 0.6-0.9 rad left on each thumb joint. Hand 124
# learned to the bar (12.70 against 10.50 deg/s): docs/experts.md, *A grasp pose for the short thumb*.
short_thumb_grasp_pose: {"12": 1.1, "13": 1.073, "15": 1.1}

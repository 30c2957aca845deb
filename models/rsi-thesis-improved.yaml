# parakin model file (docs/model-file.md). Lengths in `unit`, angles in radians.
# Thesis identified parameters (see docs/calibration.md "Thesis devices"); phi_A fixed at -pi/2.
# T_0B = Rz(phi) Tz(z_b) Tx(-r_b) Rx(alpha_b); joint j: T = Rz(theta [+ q]) Tz(d [+ q]) Tx(a) Rx(alpha) Ry(beta).
version: 1
name: "rsi-thesis-improved"
unit: inch
angle_unit: radian
branches:
  - name: "A"
    base: {phi: -1.5707963267948966, r_b: 4.500802, z_b: 0.025817, alpha_b: 1.576226}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.204473, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0.0062, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0.006262, a: -0.006451, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.96206]
    attachment_P: [0, 1.5, 0]
    sensors:
      - {channel: 18, gain: -0.002836, offset: 6.107362}
      - {channel: 19, gain: -0.002853, offset: 3.942741}
      - {channel: 20, gain: 0.002865, offset: -4.313974}
  - name: "B"
    base: {phi: 2.61099, r_b: 4.498916, z_b: 0.002522, alpha_b: 1.567791}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.191265, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0.000934, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0.000667, a: 0.002703, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.958156]
    attachment_P: [1.299038105676658, -0.75, 0]
    sensors:
      - {channel: 21, gain: -0.002862, offset: 6.136637}
      - {channel: 22, gain: -0.002897, offset: 3.938431}
      - {channel: 23, gain: 0.002916, offset: -4.425478}
  - name: "C"
    base: {phi: 0.521728, r_b: 4.496587, z_b: -0.026376, alpha_b: 1.571328}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.191572, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0.005532, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0.005784, a: -0.007306, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.943982]
    attachment_P: [-1.299038105676658, -0.75, 0]
    sensors:
      - {channel: 24, gain: -0.002902, offset: 6.260436}
      - {channel: 25, gain: -0.002876, offset: 3.900643}
      - {channel: 26, gain: 0.002833, offset: -4.259335}
T_PE:
  position: [0, 0, 0]
  rpy: [0, 0, 0]

# parakin model file (docs/model-file.md). Lengths in `unit`, angles in radians.
# Thesis identified parameters (see docs/calibration.md "Thesis devices"); phi_A fixed at -pi/2.
# T_0B = Rz(phi) Tz(z_b) Tx(-r_b) Rx(alpha_b); joint j: T = Rz(theta [+ q]) Tz(d [+ q]) Tx(a) Rx(alpha) Ry(beta).
version: 1
name: "rsi-thesis-original"
unit: inch
angle_unit: radian
branches:
  - name: "A"
    base: {phi: -1.5707963267948966, r_b: 4.509096, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.173461, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 4.034977]
    attachment_P: [0, 1.5, 0]
    sensors:
      - {channel: 18, gain: -0.002834, offset: 6.117719}
      - {channel: 19, gain: -0.002851, offset: 3.946684}
      - {channel: 20, gain: 0.002868, offset: -4.311623}
  - name: "B"
    base: {phi: 2.621135, r_b: 4.54446, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.201645, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.950613]
    attachment_P: [1.299038105676658, -0.75, 0]
    sensors:
      - {channel: 21, gain: -0.002862, offset: 6.135088}
      - {channel: 22, gain: -0.002898, offset: 3.940422}
      - {channel: 23, gain: 0.002916, offset: -4.420654}
  - name: "C"
    base: {phi: 0.527184, r_b: 4.479113, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.201614, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.956404]
    attachment_P: [-1.299038105676658, -0.75, 0]
    sensors:
      - {channel: 24, gain: -0.002903, offset: 6.258089}
      - {channel: 25, gain: -0.002875, offset: 3.899519}
      - {channel: 26, gain: 0.002829, offset: -4.267133}
T_PE:
  position: [0, 0, 0]
  rpy: [0, 0, 0]

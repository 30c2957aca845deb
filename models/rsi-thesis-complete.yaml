# parakin model file (docs/model-file.md). Lengths in `unit`, angles in radians.
# Thesis identified parameters (see docs/calibration.md "Thesis devices"); phi_A fixed at -pi/2.
# T_0B = Rz(phi) Tz(z_b) Tx(-r_b) Rx(alpha_b); joint j: T = Rz(theta [+ q]) Tz(d [+ q]) Tx(a) Rx(alpha) Ry(beta).
version: 1
name: "rsi-thesis-complete"
unit: inch
angle_unit: radian
branches:
  - name: "A"
    base: {phi: -1.5707963267948966, r_b: 4.459386, z_b: -0.07922, alpha_b: 1.534335}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.174734, alpha: -0.002523, beta: -0.009648, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0.017519, a: 0.011542, alpha: -1.565149, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: -0.042421, a: -0.057928, alpha: 1.581499, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.943473]
    attachment_P: [0, 1.5, 0]
    sensors:
      - {channel: 18, gain: -0.002848, offset: 6.155365}
      - {channel: 19, gain: -0.002851, offset: 3.960423}
      - {channel: 20, gain: 0.002876, offset: -4.326979}
  - name: "B"
    base: {phi: 2.610607, r_b: 4.4403, z_b: -0.123631, alpha_b: 1.60456}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.154711, alpha: -0.011354, beta: -0.011714, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: -0.061973, a: -0.010319, alpha: -1.567518, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: -0.08127, a: 0.073101, alpha: 1.591419, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.954465]
    attachment_P: [1.299038105676658, -0.75, 0]
    sensors:
      - {channel: 21, gain: -0.002861, offset: 6.169469}
      - {channel: 22, gain: -0.002881, offset: 3.942937}
      - {channel: 23, gain: 0.002902, offset: -4.407587}
  - name: "C"
    base: {phi: 0.520648, r_b: 4.396894, z_b: 0.161409, alpha_b: 1.580094}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.188008, alpha: -0.010068, beta: -0.022725, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0.000505, a: -0.062222, alpha: -1.576941, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: -0.113427, a: -0.027991, alpha: 1.599463, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.941367]
    attachment_P: [-1.299038105676658, -0.75, 0]
    sensors:
      - {channel: 24, gain: -0.002951, offset: 6.329081}
      - {channel: 25, gain: -0.002866, offset: 3.901511}
      - {channel: 26, gain: 0.002841, offset: -4.264591}
T_PE:
  position: [0, 0, 0]
  rpy: [0, 0, 0]

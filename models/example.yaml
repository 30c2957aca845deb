# parakin model file (docs/model-file.md). Lengths in `unit`, angles in radians.
# T_0B = Rz(phi) Tz(z_b) Tx(-r_b) Rx(alpha_b); joint j: T = Rz(theta [+ q]) Tz(d [+ q]) Tx(a) Rx(alpha) Ry(beta).
version: 1
name: "example"
unit: inch
angle_unit: radian
branches:
  - name: "1"
    base: {phi: -1.5707963267948966, r_b: 4.5, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.2, alpha: 0, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: -.inf, upper: .inf}
    centre_3: [0, 0, 4]
    attachment_P: [0, 1.5, 0]
    sensors:
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
  - name: "2"
    base: {phi: 0.5235987755982988, r_b: 4.5, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.2, alpha: 0, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: -.inf, upper: .inf}
    centre_3: [0, 0, 4]
    attachment_P: [-1.299038105676658, -0.75, 0]
    sensors:
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
  - name: "3"
    base: {phi: 2.6179938779914944, r_b: 4.5, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.2, alpha: 0, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: -.inf, upper: .inf}
    centre_3: [0, 0, 4]
    attachment_P: [1.299038105676658, -0.75, 0]
    sensors:
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
T_PE:
  position: [0, 0, 0]
  rpy: [0, 0, 0]

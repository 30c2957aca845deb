# parakin model file (docs/model-file.md). Lengths in `unit`, angles in radians.
# T_0B = Rz(phi) Tz(z_b) Tx(-r_b) Rx(alpha_b); joint j: T = Rz(theta [+ q]) Tz(d [+ q]) Tx(a) Rx(alpha) Ry(beta).
# The 3-4 form (thesis chapter 4): branches 0 and 1 are concurrent (equal attachment_P).
version: 1
name: "four-branch-eight-modes"
unit: inch
angle_unit: radian
branches:
  - name: "A"
    base: {phi: 1.5707963267948966, r_b: -3.0814879110195774e-33, z_b: 0, alpha_b: 1.2793395323170296}
    joints:
      - {type: revolute, theta: 0, d: -0.2563443656129028, a: -0.7532571319898671, alpha: 2.2781509630158454, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 1.2, alpha: 0.6, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0.9, alpha: -0.4, beta: 0, lower: -.inf, upper: .inf}
    centre_3: [0, 0, 0]
    attachment_P: [0, 0, 0]
    sensors:
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
  - name: "D"
    base: {phi: 1.5707963267948966, r_b: -0, z_b: -3.5, alpha_b: 0.19739555984988041}
    joints:
      - {type: revolute, theta: 0, d: 3.009650497297045, a: -0.6967456194298717, alpha: 2.2781509630158454, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 1.2, alpha: 0.6, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0.9, alpha: -0.4, beta: 0, lower: -.inf, upper: .inf}
    centre_3: [0, 0, 0]
    attachment_P: [0, 0, 0]
    sensors:
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
  - name: "B"
    base: {phi: 1.5707963267948966, r_b: 2.465190328815662e-32, z_b: 0.040000000000000036, alpha_b: 1.1902899496825317}
    joints:
      - {type: prismatic, theta: 0, d: 1.750586641123031, a: -1.5752223315283227, alpha: -3.017088431077418, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0.8, alpha: -0.9, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 1.1, alpha: 0.3, beta: 0, lower: -.inf, upper: .inf}
    centre_3: [0, 0, 0]
    attachment_P: [2.1931712199461306, 0, 0]
    sensors:
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
  - name: "C"
    base: {phi: 1.5707963267948966, r_b: -0, z_b: 1.2000000000000004, alpha_b: 2.7610862764774287}
    joints:
      - {type: prismatic, theta: 0, d: 1.0338288661039945, a: -0.4024593272515455, alpha: 1.4918334625142582, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 1, alpha: 1.2, beta: 0, lower: -.inf, upper: .inf}
      - {type: revolute, theta: 0, d: 0, a: 0.7, alpha: 0.5, beta: 0, lower: -.inf, upper: .inf}
    centre_3: [0, 0, 0]
    attachment_P: [0.36932820959591794, 1.7982204185240123, 0]
    sensors:
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: -1, gain: 0, offset: 0}
T_PE:
  position: [0, 0, 0]
  rpy: [0, 0, 0]

# parakin model file (docs/model-file.md). Lengths in `unit`, angles in radians.
# T_0B = Rz(phi) Tz(z_b) Tx(-r_b) Rx(alpha_b); joint j: T = Rz(theta [+ q]) Tz(d [+ q]) Tx(a) Rx(alpha) Ry(beta).
# The RSI hand controller with a fourth branch D (base at -150 deg, midway between A and B)
# whose end meets A's: the 3-4 form of thesis chapter 4, with 2-2-2-2 sensing (joint 2 of
# every branch unsensed; eight potentiometers on ch18..ch25). Branches 0 and 1 (A, D) are the
# concurrent pair. Of D's placements and the unsensed joint, this one is the least sensitive
# to noise (test/bench/HCD_RESULTS.md).
version: 1
name: "rsi-four-branch"
unit: inch
angle_unit: radian
branches:
  - name: "A"
    base: {phi: -1.5707963267948966, r_b: 4.5, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.2, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.971]
    attachment_P: [0, 1.5, 0]
    sensors:
      - {channel: 18, gain: -0.002835, offset: 6.107738}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: 19, gain: 0.002866, offset: -4.312349}
  - name: "D"
    base: {phi: -2.6179938779914944, r_b: 4.5, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.2, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.971]
    attachment_P: [0, 1.5, 0]
    sensors:
      - {channel: 20, gain: -0.002835, offset: 6.107738}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: 21, gain: 0.002866, offset: -4.312349}
  - name: "B"
    base: {phi: 2.6179938779914944, r_b: 4.5, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.2, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.971]
    attachment_P: [1.299038105676658, -0.75, 0]
    sensors:
      - {channel: 22, gain: -0.002862, offset: 6.137053}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: 23, gain: 0.002916, offset: -4.426159}
  - name: "C"
    base: {phi: 0.5235987755982988, r_b: 4.5, z_b: 0, alpha_b: 1.5707963267948966}
    joints:
      - {type: revolute, theta: 0, d: 0, a: 3.2, alpha: 0, beta: 0, lower: -1.5707963267948966, upper: 2.0943951023931953}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: -1.5707963267948966, beta: 0, lower: -3.141592653589793, upper: 0}
      - {type: revolute, theta: 0, d: 0, a: 0, alpha: 1.5707963267948966, beta: 0, lower: 0.5235987755982988, upper: 3.141592653589793}
    centre_3: [0, 0, 3.971]
    attachment_P: [-1.299038105676658, -0.75, 0]
    sensors:
      - {channel: 24, gain: -0.0029, offset: 6.264743}
      - {channel: -1, gain: 0, offset: 0}
      - {channel: 25, gain: 0.002834, offset: -4.257495}
T_PE:
  position: [0, 0, 0]
  rpy: [0, 0, 0]

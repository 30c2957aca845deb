@ Call counters for the double-precision routines the single-precision FPU lacks: the image
@ is linked with -Wl,--wrap=<routine> for each routine below (soft_double.hpp lists them in
@ this order), so every call from compiled code lands here, is counted in
@ soft_double_calls[index] and by its return address, and goes on to the routine. The core
@ registers are saved around the count and no VFP register is touched, so the routines'
@ own calling conventions (base or VFP) pass through. Each wrapper has its own section:
@ --gc-sections keeps only those of routines the image calls.
  .syntax unified
  .thumb

  .macro counted name, index
  .section .text.__wrap_\name,"ax",%progbits
  .global __wrap_\name
  .type __wrap_\name, %function
  .thumb_func
__wrap_\name:
  push {r0-r3, ip, lr}
  mov r0, lr
  movs r1, #\index
  bl soft_double_note
  pop {r0-r3, ip, lr}
  b.w __real_\name
  .endm

@ r0: the return address of the counted call, r1: the routine's index. Counts the call in
@ soft_double_calls[r1] and by return address in soft_double_callers (pairs of address and
@ count, the first 128 addresses seen). Uses r0-r3 only.
  .section .text.soft_double_note,"ax",%progbits
  .type soft_double_note, %function
  .thumb_func
soft_double_note:
  ldr r2, =soft_double_calls
  ldr r3, [r2, r1, lsl #2]
  adds r3, r3, #1
  str r3, [r2, r1, lsl #2]
  ldr r2, =soft_double_callers
  movs r1, #0
1:
  ldr r3, [r2]
  cmp r3, r0
  beq 3f
  cmp r3, #0
  beq 2f
  adds r2, r2, #8
  adds r1, r1, #1
  cmp r1, #128
  blo 1b
  bx lr
2:
  str r0, [r2]
3:
  ldr r3, [r2, #4]
  adds r3, r3, #1
  str r3, [r2, #4]
  bx lr
  .ltorg

  counted __aeabi_dadd, 0
  counted __aeabi_dsub, 1
  counted __aeabi_drsub, 2
  counted __aeabi_dmul, 3
  counted __aeabi_ddiv, 4
  counted __aeabi_dcmpeq, 5
  counted __aeabi_dcmplt, 6
  counted __aeabi_dcmple, 7
  counted __aeabi_dcmpge, 8
  counted __aeabi_dcmpgt, 9
  counted __aeabi_dcmpun, 10
  counted __aeabi_f2d, 11
  counted __aeabi_d2f, 12
  counted __aeabi_d2iz, 13
  counted __aeabi_d2uiz, 14
  counted __aeabi_i2d, 15
  counted __aeabi_ui2d, 16
  counted __aeabi_l2d, 17
  counted __aeabi_ul2d, 18
  counted __aeabi_d2lz, 19
  counted __aeabi_d2ulz, 20
  counted sqrt, 21
  counted exp, 22
  counted log, 23
  counted pow, 24
  counted sin, 25
  counted cos, 26
  counted atan2, 27
  counted acos, 28
  counted asin, 29
  counted erfc, 30
  counted hypot, 31
  counted atan, 32
  counted cbrt, 33
  counted fmod, 34
  counted remainder, 35
  counted tan, 36
  counted floor, 37
  counted ceil, 38
  counted round, 39
  counted erf, 40
  counted log1p, 41
  counted expm1, 42
  counted __aeabi_dneg, 43
  counted rint, 44
  counted fabs, 45
  counted scalbn, 46
  counted trunc, 47
  counted lround, 48

  .bss
  .align 2
  .global soft_double_calls
soft_double_calls:
  .space 4 * 49
  .global soft_double_callers
soft_double_callers:
  .space 8 * 128

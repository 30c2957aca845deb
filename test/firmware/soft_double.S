@ Call counters for the double-precision routines the single-precision FPU lacks: the image
@ is linked with -Wl,--wrap=<routine> for each routine below (soft_double.hpp lists them in
@ this order), so every call from compiled code lands here, is counted in
@ soft_double_calls[index] and goes on to the routine. Only ip and flags are used, so the
@ routines' own calling conventions (base or VFP) pass through untouched.
  .syntax unified
  .thumb

  .macro counted name, index
  .text
  .global __wrap_\name
  .type __wrap_\name, %function
  .thumb_func
__wrap_\name:
  push {r4}
  ldr ip, =soft_double_calls + 4 * \index
  ldr r4, [ip]
  adds r4, r4, #1
  str r4, [ip]
  pop {r4}
  b.w __real_\name
  .ltorg
  .endm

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

  .bss
  .align 2
  .global soft_double_calls
soft_double_calls:
  .space 4 * 32

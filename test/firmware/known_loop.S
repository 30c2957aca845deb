@ known_loop(n): a loop of exactly 2 n + 1 instructions (n >= 1), for checking the
@ instruction clock: subs + bne per iteration, then bx.
  .syntax unified
  .thumb
  .text
  .global known_loop
  .type known_loop, %function
  .thumb_func
known_loop:
1:
  subs r0, r0, #1
  bne 1b
  bx lr
  .size known_loop, . - known_loop

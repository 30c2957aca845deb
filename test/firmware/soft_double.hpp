// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Calls to the software double-precision routines, counted by soft_double.S.
#include <cstdint>

namespace parakin::firmware {

inline constexpr int soft_double_routines = 49;
/// In soft_double.S's order; the image's link line wraps each of them.
inline constexpr const char* soft_double_names[soft_double_routines] = {"__aeabi_dadd",
                                                                        "__aeabi_dsub",
                                                                        "__aeabi_drsub",
                                                                        "__aeabi_dmul",
                                                                        "__aeabi_ddiv",
                                                                        "__aeabi_dcmpeq",
                                                                        "__aeabi_dcmplt",
                                                                        "__aeabi_dcmple",
                                                                        "__aeabi_dcmpge",
                                                                        "__aeabi_dcmpgt",
                                                                        "__aeabi_dcmpun",
                                                                        "__aeabi_f2d",
                                                                        "__aeabi_d2f",
                                                                        "__aeabi_d2iz",
                                                                        "__aeabi_d2uiz",
                                                                        "__aeabi_i2d",
                                                                        "__aeabi_ui2d",
                                                                        "__aeabi_l2d",
                                                                        "__aeabi_ul2d",
                                                                        "__aeabi_d2lz",
                                                                        "__aeabi_d2ulz",
                                                                        "sqrt",
                                                                        "exp",
                                                                        "log",
                                                                        "pow",
                                                                        "sin",
                                                                        "cos",
                                                                        "atan2",
                                                                        "acos",
                                                                        "asin",
                                                                        "erfc",
                                                                        "hypot",
                                                                        "atan",
                                                                        "cbrt",
                                                                        "fmod",
                                                                        "remainder",
                                                                        "tan",
                                                                        "floor",
                                                                        "ceil",
                                                                        "round",
                                                                        "erf",
                                                                        "log1p",
                                                                        "expm1",
                                                                        "__aeabi_dneg",
                                                                        "rint",
                                                                        "fabs",
                                                                        "scalbn",
                                                                        "trunc",
                                                                        "lround"};
/// Calling addresses of the counted routines (return address, Thumb bit set) and their calls.
inline constexpr int soft_double_caller_slots = 128;

}  // namespace parakin::firmware

extern "C" volatile std::uint32_t soft_double_calls[parakin::firmware::soft_double_routines];
extern "C" volatile std::uint32_t soft_double_callers[2 * parakin::firmware::soft_double_caller_slots];

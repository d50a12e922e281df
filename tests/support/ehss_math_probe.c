/*
 * The functions of fmu_common/c/ehss_math.h as exported symbols, for
 * tests/test_fmu_ehss_math.py (compiled there with fmu_common.build.compile_library).
 */
#include "ehss_math.h"

#if defined(_WIN32)
#define PROBE_EXPORT __declspec(dllexport)
#else
#define PROBE_EXPORT __attribute__((visibility("default")))
#endif

PROBE_EXPORT double probe_tanh(double x) { return ehss_tanh(x); }
PROBE_EXPORT double probe_log(double x) { return ehss_log(x); }
PROBE_EXPORT double probe_sin(double x) { return ehss_sin(x); }
PROBE_EXPORT double probe_cos(double x) { return ehss_cos(x); }
PROBE_EXPORT double probe_expm1(double x) { return ehss_expm1(x); }
PROBE_EXPORT double probe_exp(double x) { return ehss_exp(x); }
PROBE_EXPORT double probe_floor(double x) { return ehss_floor(x); }
PROBE_EXPORT double probe_ceil(double x) { return ehss_ceil(x); }
PROBE_EXPORT double probe_round_half_even(double x) { return ehss_round_half_even(x); }

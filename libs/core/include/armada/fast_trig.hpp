#pragma once
/// sin and cos together, for the plant's hot path (the RK4 stages need 4 n of them per
/// sub-step). Cody-Waite reduction by pi/2 and fdlibm's minimax kernels on [-pi/4, pi/4];
/// accurate to about 1 ulp for |x| < 1e5, where libm takes over. Pure arithmetic, so the
/// result is the same on every IEEE-754 machine (libm's need not be).
#include <cmath>

namespace armada {

inline void fast_sincos(double x, double& s, double& c) {
  if (!(std::fabs(x) < 1e5)) {  // large or NaN: let libm handle it
    s = std::sin(x);
    c = std::cos(x);
    return;
  }
  constexpr double two_over_pi = 6.36619772367581382433e-01;
  constexpr double pio2_1 = 1.57079632673412561417e+00;   // first 33 bits of pi/2
  constexpr double pio2_1t = 6.07710050650619224932e-11;  // pi/2 - pio2_1
  // Round to nearest without a libm call (nearbyint is not inlined without SSE4.1).
  constexpr double round_magic = 6755399441055744.0;  // 1.5 * 2^52
  const double k = (x * two_over_pi + round_magic) - round_magic;
  const double r0 = x - k * pio2_1;  // exact: k has few bits, pio2_1 has 33
  const double w0 = k * pio2_1t;
  const double r = r0 - w0;
  const double rt = (r0 - r) - w0;  // tail of the reduced argument
  const double z = r * r;
  // fdlibm __kernel_sin / __kernel_cos coefficients.
  constexpr double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
                   S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
                   S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
  constexpr double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
                   C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
                   C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
  const double ps = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
  const double sr = r - ((z * (0.5 * rt - r * z * ps) - rt) - z * r * S1);
  const double pc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
  const double hz = 0.5 * z;
  const double wc = 1.0 - hz;
  const double cr = wc + (((1.0 - wc) - hz) + (z * pc - r * rt));
  switch (static_cast<long>(k) & 3) {
    case 0: s = sr; c = cr; break;
    case 1: s = cr; c = -sr; break;
    case 2: s = -sr; c = -cr; break;
    default: s = -cr; c = sr; break;
  }
}

}  // namespace armada

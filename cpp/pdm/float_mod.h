// Python's / numpy's float modulo, so that angle wrapping in C++ equals the former numpy code's.
#pragma once

#include <cmath>

namespace sng::pdm {

// a mod b with the sign of the divisor (Python's `a % b` on floats, numpy's np.remainder).
inline double FloorMod(double a, double b) {
  double mod = std::fmod(a, b);
  if (mod != 0.0) {
    if ((b < 0.0) != (mod < 0.0)) mod += b;
  } else {
    mod = std::copysign(0.0, b);
  }
  return mod;
}

}  // namespace sng::pdm

#pragma once
// Numbers as the messages print them.

#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>

namespace mocap {

// `v` to `significant` digits, in the shorter of fixed and scientific ("0.0541", "12.3").
inline std::string Significant(double v, int significant = 3) {
  std::ostringstream s;
  s.precision(significant);
  s << v;
  return s.str();
}

// A length given in metres, as millimetres with one decimal ("12.5 mm").
inline std::string MillimetresText(double metres) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f mm", metres * 1000);
  return text;
}

// A length in metres rounded to the micrometre: what a file or a message needs, in fewer digits.
inline double RoundedToMicrometre(double metres) { return std::round(metres * 1e6) / 1e6; }

}  // namespace mocap

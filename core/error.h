#pragma once
// Error channels (after Ceres and Drake): bad user input throws InputError with a message
// that names the file, line or field; broken internal invariants abort via MOCAP_CHECK.

#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>

namespace mocap {

// Bad input from a user (file, flag, packet): the message names the file, line or field.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A failure of the environment (no GL context, disk full): not the user's input, not a bug.
class RuntimeFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace mocap

// Internal invariant, always on: a failure is a bug in mocap, so it aborts with the location.
#define MOCAP_CHECK(cond)                                                                    \
  do {                                                                                       \
    if (!(cond)) {                                                                           \
      std::fprintf(stderr, "%s:%d: internal check failed: %s\n", __FILE__, __LINE__, #cond); \
      std::abort();                                                                          \
    }                                                                                        \
  } while (false)

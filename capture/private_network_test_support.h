#pragma once
// Tests of the live rig run their cameras inside a network namespace of their own: loopback up
// and 127.0.0.2 .. 127.0.0.(1 + n) on it, one address per fake camera (the GigE Vision control
// port is fixed, so each camera needs its own address). Nothing leaves the process's namespace,
// and tests that run at once do not collide. Needs root, or unprivileged user namespaces.

#include <sched.h>

#include <cstdlib>
#include <string>

namespace mocap::capture {

// 127.0.0.2 .. 127.0.0.(1 + n) on loopback. OpenMPI finds no network for its out-of-band
// channel once loopback has a second address (unless told --mca oob_tcp_if_include lo): add
// them only where fake cameras need them.
inline bool AddLoopbackAddresses(int addresses, std::string* why) {
  for (int k = 2; k < 2 + addresses; ++k) {
    const std::string cmd = "ip addr add 127.0.0." + std::to_string(k) + "/8 dev lo";
    if (std::system(cmd.c_str()) != 0) {
      *why = cmd + " failed";
      return false;
    }
  }
  return true;
}

// Moves this process (and the children it starts from now on) into a new network namespace
// with `addresses` extra loopback addresses; false with the reason in `why` when it cannot.
inline bool EnterPrivateNetwork(int addresses, std::string* why) {
  if (unshare(CLONE_NEWNET) != 0 && unshare(CLONE_NEWUSER | CLONE_NEWNET) != 0) {
    *why = "cannot make a network namespace here (needs root or user namespaces)";
    return false;
  }
  if (std::system("ip link set lo up") != 0) {
    *why = "ip link set lo up failed (is iproute2 installed?)";
    return false;
  }
  return AddLoopbackAddresses(addresses, why);
}

}  // namespace mocap::capture

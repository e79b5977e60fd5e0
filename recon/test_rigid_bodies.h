#pragma once
// Shared by the rigid body tests: random layouts as a designed body's are.

#include <random>
#include <string>

#include "core/error.h"
#include "core/random_draws.h"
#include "recon/rigid_body.h"

namespace mocap::recon {

// A layout of `n` markers in a box of `half_extent_m` either way, `min_apart_m` or more apart
// (a designed body's markers are spread: three 14 mm apart leave its turn to 0.6 mm of noise),
// that the validation takes (a draw close to symmetric is drawn again).
inline RigidBodyDefinition RandomRigidBody(std::mt19937& rng, int n, const std::string& name,
                                           double min_apart_m = 0.04, double half_extent_m = 0.1) {
  std::uniform_real_distribution<double> coordinate(-half_extent_m, half_extent_m);
  RigidBodyDefinition body;
  body.name = name;
  while (true) {
    body.markers.clear();
    for (int i = 0; i < n; ++i) body.markers.push_back(Draw3(coordinate, rng));
    bool apart = true;
    for (int i = 0; i < n; ++i)
      for (int j = i + 1; j < n; ++j)
        apart = apart && (body.markers[i] - body.markers[j]).norm() >= min_apart_m;
    if (!apart) continue;
    try {
      ValidateRigidBody(body, {});
      return body;
    } catch (const InputError&) {
    }
  }
}

}  // namespace mocap::recon

#pragma once
// Rigid body files (YAML): the bodies a take tracks, as `mocap body define` writes them and the
// twin's scenarios and the live rig read them.
//
//   format: mocap-rigid-bodies
//   version: 1
//   bodies:
//     - name: drone
//       diameter_m: 0.014              # the markers' diameter
//       pivot_m: [0, 0, 0]             # the point whose pose is reported, in the body's frame
//       markers: [[0.06, 0.01, 0], [-0.05, 0.07, 0.01], ...]   # M1, M2, ... in the body's frame
//       start_position_m: [1, 0, 1]    # optional: where it is when a take starts (tells bodies
//                                      # of one layout apart)

#include <string>
#include <string_view>
#include <vector>

#include "core/yaml_util.h"
#include "recon/rigid_body.h"

namespace mocap::io {

// Writes the bodies; RuntimeFailure naming the path when it cannot.
void WriteRigidBodies(const std::vector<recon::RigidBodyDefinition>& bodies,
                      const std::string& path);
// Reads and validates (recon::ValidateRigidBody) every body; InputError naming the file, line
// and body on bad content.
std::vector<recon::RigidBodyDefinition> ReadRigidBodies(const std::string& path);
// The keys of one entry of a `bodies:` list.
const std::vector<std::string_view>& RigidBodyKeys();
// One entry of a `bodies:` list (or of a scenario's `rigid_bodies:`, whose entries add the
// keys in `more_keys`), validated; InputError naming the file, line and body.
recon::RigidBodyDefinition ParseRigidBody(const YamlNode& entry,
                                          const std::vector<std::string>& more_keys = {});

}  // namespace mocap::io

#pragma once
// Minimum-cost assignment (the Hungarian method, shortest augmenting paths, O(n^2 m)).

#include <Eigen/Core>
#include <vector>

namespace mocap::recon {

// Assigns each row of `cost` (rows <= cols) to a distinct column minimizing the total; entries
// at or above `forbidden` are never chosen. Returns the column of each row, or -1 where a row
// could only take a forbidden entry.
std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost, double forbidden);

}  // namespace mocap::recon

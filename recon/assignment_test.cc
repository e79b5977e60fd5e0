// SolveAssignment against brute force on random cost matrices with forbidden entries.

#include "recon/assignment.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <algorithm>
#include <numeric>
#include <random>

namespace mocap::recon {
namespace {

TEST(Assignment, MatchesBruteForceAndHonoursForbiddenEntries) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0, 10);
  for (int trial = 0; trial < 50; ++trial) {
    const int rows = 1 + trial % 5, cols = rows + trial % 3;
    Eigen::MatrixXd cost(rows, cols);
    for (int i = 0; i < rows; ++i) {
      for (int j = 0; j < cols; ++j) cost(i, j) = u(rng) < 1.5 ? 1e30 : u(rng);
    }
    const std::vector<int> got = SolveAssignment(cost, 1e30);
    // Brute force over column permutations: most rows assigned, then least cost.
    std::vector<int> cols_perm(cols);
    std::iota(cols_perm.begin(), cols_perm.end(), 0);
    int best_n = -1;
    double best_cost = 1e300;
    do {
      int n = 0;
      double c = 0;
      for (int i = 0; i < rows; ++i) {
        if (cost(i, cols_perm[i]) < 1e30) {
          ++n;
          c += cost(i, cols_perm[i]);
        }
      }
      if (n > best_n || (n == best_n && c < best_cost - 1e-12)) {
        best_n = n;
        best_cost = c;
      }
    } while (std::next_permutation(cols_perm.begin(), cols_perm.end()));
    int n = 0;
    double c = 0;
    std::vector<bool> used(cols, false);
    for (int i = 0; i < rows; ++i) {
      if (got[i] < 0) continue;
      EXPECT_LT(cost(i, got[i]), 1e30);
      EXPECT_FALSE(used[got[i]]);
      used[got[i]] = true;
      ++n;
      c += cost(i, got[i]);
    }
    EXPECT_EQ(n, best_n) << "trial " << trial;
    EXPECT_NEAR(c, best_cost, 1e-9) << "trial " << trial;
  }
}

}  // namespace
}  // namespace mocap::recon

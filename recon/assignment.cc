#include "recon/assignment.h"

#include <limits>

namespace mocap::recon {

std::vector<int> SolveAssignment(const Eigen::MatrixXd& cost_in, double forbidden) {
  const int rows = static_cast<int>(cost_in.rows());
  const int cols = static_cast<int>(cost_in.cols());
  if (rows == 0) return {};
  // Square the problem up to max(rows, cols) with dummy entries that cost `forbidden`, so that
  // a row whose only options are forbidden takes a dummy column instead.
  const int n = std::max(rows, cols) + rows;
  auto cost = [&](int i, int j) {  // 1-based
    if (i > rows || j > cols) return forbidden;
    const double c = cost_in(i - 1, j - 1);
    return c < forbidden ? c : forbidden * 2;
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0), v(n + 1, 0), minv(n + 1);
  std::vector<int> p(n + 1, 0), way(n + 1, 0);
  std::vector<char> used(n + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = cost(i0, j) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> result(rows, -1);
  for (int j = 1; j <= cols; ++j) {
    const int i = p[j];
    if (i >= 1 && i <= rows && cost_in(i - 1, j - 1) < forbidden) result[i - 1] = j - 1;
  }
  return result;
}

}  // namespace mocap::recon

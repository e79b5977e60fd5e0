#include "recon/lframe_fit.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <sstream>

#include "core/number_text.h"
#include "recon/triangulation.h"

namespace mocap::recon {
namespace {

constexpr double kUnseenPx = 1e6;  // a point behind a camera

// The reprojection error (px, summed over both) of one point seen by two cameras.
double PairCost(const RigCamera& a, const Eigen::Vector2d& pa, const RigCamera& b,
                const Eigen::Vector2d& pb) {
  const auto x = TriangulateDlt({{&a, pa}, {&b, pb}});
  if (!x) return kUnseenPx;
  const auto qa = a.Project(*x), qb = b.Project(*x);
  if (!qa || !qb) return kUnseenPx;
  return (*qa - pa).norm() + (*qb - pb).norm();
}

// For cameras c and d: whether d sees the long arm's ends the other way round from c, and how
// sure that is (the cost of the other pairing minus this one's, px).
struct Parity {
  bool swapped = false;
  double margin = 0;
};
Parity RelativeParity(const RigCamera& c, const LFrameImage& ic, const RigCamera& d,
                      const LFrameImage& id) {
  const double same = PairCost(c, ic[0], d, id[0]) + PairCost(c, ic[2], d, id[2]);
  const double crossed = PairCost(c, ic[0], d, id[2]) + PairCost(c, ic[2], d, id[0]);
  return {crossed < same, std::abs(crossed - same)};
}

// Per camera of `seeing`: whether to swap its ends so that all agree with the first camera of
// the tree: Prim's maximum spanning tree over the pairs' margins.
std::vector<bool> AgreeingSwaps(const std::vector<RigCamera>& cameras,
                                const std::vector<std::optional<LFrameImage>>& images,
                                const std::vector<int>& seeing) {
  const size_t n = seeing.size();
  std::vector<std::vector<Parity>> parity(n, std::vector<Parity>(n));
  for (size_t i = 0; i < n; ++i) {
    for (size_t j = i + 1; j < n; ++j) {
      parity[i][j] = parity[j][i] = RelativeParity(cameras[seeing[i]], *images[seeing[i]],
                                                   cameras[seeing[j]], *images[seeing[j]]);
    }
  }
  std::vector<bool> swap(cameras.size(), false), in_tree(n, false);
  in_tree[0] = true;
  for (size_t added = 1; added < n; ++added) {
    double best = -1;
    size_t from = 0, to = 0;
    for (size_t i = 0; i < n; ++i) {
      if (!in_tree[i]) continue;
      for (size_t j = 0; j < n; ++j) {
        if (!in_tree[j] && parity[i][j].margin > best) {
          best = parity[i][j].margin;
          from = i;
          to = j;
        }
      }
    }
    in_tree[to] = true;
    swap[seeing[to]] = swap[seeing[from]] != parity[from][to].swapped;
  }
  return swap;
}

std::optional<Eigen::Vector3d> Triangulate(const std::vector<RigCamera>& cameras,
                                           const std::vector<std::optional<LFrameImage>>& images,
                                           const std::vector<int>& using_cameras, int marker) {
  std::vector<PointView> views;
  for (int c : using_cameras) views.push_back({&cameras[c], (*images[c])[marker]});
  return TriangulateDlt(views);
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / M_PI;
}

// Fits the frame with `using_cameras` (their images already agreeing): fitted, residual, angle,
// every camera's reprojection.
LFrameFit FitWith(const std::vector<RigCamera>& cameras,
                  const std::vector<std::optional<LFrameImage>>& images,
                  const std::array<Eigen::Vector3d, 4>& known,
                  const std::vector<int>& using_cameras) {
  LFrameFit fit;
  fit.reprojection_px.assign(cameras.size(), -1);
  std::array<std::optional<Eigen::Vector3d>, 4> measured;
  Eigen::Matrix<double, 3, Eigen::Dynamic> from(3, 4), to(3, 4);
  int found = 0;
  for (int k = 0; k < 4; ++k) {
    measured[k] = Triangulate(cameras, images, using_cameras, k);
    if (!measured[k]) continue;
    from.col(found) = *measured[k];
    to.col(found) = known[k];
    ++found;
  }
  if (found < 3) return fit;
  from.conservativeResize(3, found);
  to.conservativeResize(3, found);
  const Eigen::Matrix4d m = Eigen::umeyama(from, to, /*with_scaling=*/false);
  fit.fitted = true;
  fit.world_from_solve.rotation = Eigen::Quaterniond(Eigen::Matrix3d(m.topLeftCorner<3, 3>()));
  fit.world_from_solve.translation = m.topRightCorner<3, 1>();
  double sum = 0;
  for (int k = 0; k < found; ++k)
    sum += (fit.world_from_solve * Eigen::Vector3d(from.col(k)) - to.col(k)).squaredNorm();
  fit.residual_mm = 1000 * std::sqrt(sum / found);
  if (measured[0] && measured[1] && measured[3]) {
    const double angle = AngleDeg(*measured[1] - *measured[0], *measured[3] - *measured[0]);
    fit.angle_error_deg = std::abs(angle - AngleDeg(known[1] - known[0], known[3] - known[0]));
  }
  const Rigid3d solve_from_world = fit.world_from_solve.Inverse();
  for (size_t c = 0; c < cameras.size(); ++c) {
    if (!images[c]) continue;
    double worst = 0;
    for (int k = 0; k < 4; ++k) {
      const auto p = cameras[c].Project(solve_from_world * known[k]);
      worst = std::max(worst, p ? (*p - (*images[c])[k]).norm() : kUnseenPx);
    }
    fit.reprojection_px[c] = worst;
  }
  return fit;
}

}  // namespace

LFrameFit FitLFrame(const std::vector<RigCamera>& cameras,
                    const std::vector<std::optional<LFrameImage>>& given,
                    const std::array<Eigen::Vector3d, 4>& known, const LFrameLimits& limits) {
  std::vector<int> seeing;
  for (size_t c = 0; c < given.size(); ++c) {
    if (given[c]) seeing.push_back(static_cast<int>(c));
  }
  if (seeing.size() < 2) return {};
  // 1. The cameras agree on which end is which.
  std::vector<std::optional<LFrameImage>> images = given;
  const std::vector<bool> swap = AgreeingSwaps(cameras, images, seeing);
  for (int c : seeing) {
    if (swap[c]) std::swap((*images[c])[0], (*images[c])[2]);
  }
  // 2. The corner is the end nearer the short arm's marker, in metres.
  const auto end0 = Triangulate(cameras, images, seeing, 0),
             end2 = Triangulate(cameras, images, seeing, 2);
  const auto arm = Triangulate(cameras, images, seeing, 3);
  if (end0 && end2 && arm) {
    const double as_labeled = std::abs((*end0 - *arm).norm() - (known[0] - known[3]).norm()) +
                              std::abs((*end2 - *arm).norm() - (known[2] - known[3]).norm());
    const double turned = std::abs((*end2 - *arm).norm() - (known[0] - known[3]).norm()) +
                          std::abs((*end0 - *arm).norm() - (known[2] - known[3]).norm());
    if (turned < as_labeled) {
      for (int c : seeing) std::swap((*images[c])[0], (*images[c])[2]);
    }
  }
  std::vector<int> relabeled;
  for (int c : seeing) {
    if (((*images[c])[0] - (*given[c])[0]).norm() > 1e-9) relabeled.push_back(c);
  }
  // 3. Fitted; cameras that disagree with the fit are left out of it, the worst first.
  std::vector<int> using_cameras = seeing, left_out;
  LFrameFit fit = FitWith(cameras, images, known, using_cameras);
  while (fit.fitted && using_cameras.size() > 2) {
    const auto worst = std::max_element(
        using_cameras.begin(), using_cameras.end(),
        [&](int a, int b) { return fit.reprojection_px[a] < fit.reprojection_px[b]; });
    if (fit.reprojection_px[*worst] <= limits.max_reprojection_px) break;
    left_out.push_back(*worst);
    using_cameras.erase(worst);
    fit = FitWith(cameras, images, known, using_cameras);
  }
  // 4. Checked. A frame that no set of cameras fits is not the known one (or the rig is wrong):
  // it is reported as every camera sees it, none left out.
  auto shape_problem = [&](const LFrameFit& f) {
    std::ostringstream p;
    if (f.residual_mm > limits.max_residual_mm) {
      p << "L-frame residual " << Significant(f.residual_mm) << " mm (limit "
        << Significant(limits.max_residual_mm) << " mm)";
    } else if (f.angle_error_deg > limits.max_angle_error_deg) {
      p << "the L-frame's corner measures " << Significant(f.angle_error_deg)
        << " deg off its known angle (limit " << Significant(limits.max_angle_error_deg) << " deg)";
    }
    return p.str();
  };
  if (fit.fitted && !left_out.empty() && !shape_problem(fit).empty()) {
    using_cameras = seeing;
    left_out.clear();
    fit = FitWith(cameras, images, known, using_cameras);
  }
  fit.relabeled = relabeled;
  fit.left_out = left_out;
  if (!fit.fitted) {
    fit.problem = "the L-frame's markers could not be triangulated";
    return fit;
  }
  std::ostringstream problem;
  problem << shape_problem(fit);
  for (int c : using_cameras) {
    if (fit.reprojection_px[c] > limits.max_reprojection_px) {
      problem << (problem.tellp() > 0 ? "; " : "") << cameras[c].name << " sees the fitted L-frame "
              << Significant(fit.reprojection_px[c]) << " px off its image";
    }
  }
  fit.problem = problem.str();
  return fit;
}

}  // namespace mocap::recon

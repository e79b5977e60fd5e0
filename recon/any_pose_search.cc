#include "recon/any_pose_search.h"

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>

#include "core/rigid3.h"

namespace mocap::recon {
namespace {

// Each labeled marker outside a fitted cluster needs this many distances that hold (one
// distance is a shell that a ghost falls into too easily).
constexpr int kMinSupport = 2;
constexpr double kMaxLeafDistanceM = 0.2;
// Work caps: nodes of one chain's search, labelings kept per chain.
constexpr int kMaxSearchNodes = 20000;
constexpr int kLeavesPerChain = 6;

}  // namespace

AnyPoseSearch::AnyPoseSearch(const std::vector<Eigen::Vector3d>& points, const SubjectShape& shape,
                             const AnyPoseOptions& o)
    : pts_(points), s_(shape), o_(o), np_(static_cast<int>(points.size())), nm_(shape.num_markers) {
  dist_ = Eigen::MatrixXd::Zero(np_, np_);
  nb_.resize(np_);
  for (int i = 0; i < np_; ++i) {
    for (int j = 0; j < np_; ++j) {
      if (i == j) continue;
      dist_(i, j) = (pts_[i] - pts_[j]).norm();
      nb_[i].push_back({dist_(i, j), j});
    }
    std::sort(nb_[i].begin(), nb_[i].end());
  }
  cluster_of_.assign(nm_, -1);
  for (int c = 0; c < static_cast<int>(s_.clusters.size()); ++c) {
    for (int m : s_.clusters[c].markers) cluster_of_[m] = c;
  }
  steady_.resize(nm_);
  for (int a = 0; a < nm_; ++a) {
    for (int b = 0; b < nm_; ++b) {
      // Two clusters' markers are tied by their relative rotation, not by their distances: the
      // trunk barely bends while learning, so those distances look steady but are not.
      if (a != b && s_.distance_mean(a, b) > 0 &&
          s_.distance_spread(a, b) <= o_.max_steady_spread_m &&
          !(cluster_of_[a] >= 0 && cluster_of_[b] >= 0 && cluster_of_[a] != cluster_of_[b])) {
        steady_[a].push_back(b);
      }
    }
  }
  pivots_of_.resize(nm_);
  for (int k = 0; k < static_cast<int>(s_.pivots.size()); ++k)
    pivots_of_[s_.pivots[k].marker].push_back(k);
}

std::optional<AnyPoseMatch> AnyPoseSearch::Run() {
  const int nc = static_cast<int>(s_.clusters.size());
  std::vector<std::vector<ClusterFit>> fits(nc);
  for (int c = 0; c < nc; ++c) fits[c] = FitCluster(c);
  std::vector<Labeling> results;
  for (const Combination& combo : Combinations(fits)) {
    if (combo.count == 0) continue;
    results.push_back(LabelRest(combo));
  }
  const std::optional<Labeling> best = Resolve(results);
  if (!best || best->count < o_.min_matched) return std::nullopt;
  AnyPoseMatch match;
  match.point_of_marker = best->point_of_marker;
  match.matched = best->count;
  match.rms_m = best->terms > 0 ? std::sqrt(best->sq_sum / best->terms) : 0;
  return match;
}

std::vector<AnyPoseSearch::Combination> AnyPoseSearch::Combinations(
    const std::vector<std::vector<ClusterFit>>& fits) const {
  std::vector<Combination> combos;
  std::vector<const ClusterFit*> chosen(fits.size(), nullptr);
  Combine(fits, 0, &chosen, &combos);
  std::sort(combos.begin(), combos.end(), [](const Combination& a, const Combination& b) {
    return a.count != b.count ? a.count > b.count : a.penalty < b.penalty;
  });
  if (static_cast<int>(combos.size()) > o_.combinations) combos.resize(o_.combinations);
  return combos;
}

template <typename F>
void AnyPoseSearch::ForNeighbours(int i, double d, double gate, F&& f) const {
  auto it = std::lower_bound(nb_[i].begin(), nb_[i].end(), std::make_pair(d - gate, -1));
  for (; it != nb_[i].end() && it->first <= d + gate; ++it) f(it->second);
}

std::vector<AnyPoseSearch::ClusterFit> AnyPoseSearch::FitCluster(int c) const {
  const SubjectShape::Cluster& cl = s_.clusters[c];
  const int k = static_cast<int>(cl.markers.size());
  std::vector<ClusterFit> out;
  std::vector<std::vector<int>> seen;
  for (int u = 0; u < k; ++u) {
    for (int v = u + 1; v < k; ++v) {
      for (int w = v + 1; w < k; ++w) {
        const int mu = cl.markers[u], mv = cl.markers[v], mw = cl.markers[w];
        const double duv = (cl.shape[u] - cl.shape[v]).norm(),
                     duw = (cl.shape[u] - cl.shape[w]).norm();
        const double dvw = (cl.shape[v] - cl.shape[w]).norm();
        for (int i = 0; i < np_; ++i) {
          ForNeighbours(i, duv, Gate(mu, mv), [&](int j) {
            ForNeighbours(i, duw, Gate(mu, mw), [&](int l) {
              if (l == j || std::abs(dist_(j, l) - dvw) > Gate(mv, mw)) return;
              std::vector<int> point(k, -1);
              point[u] = i;
              point[v] = j;
              point[w] = l;
              std::optional<ClusterFit> fit = Complete(c, point);
              if (!fit || std::find(seen.begin(), seen.end(), fit->point) != seen.end()) return;
              seen.push_back(fit->point);
              out.push_back(std::move(*fit));
            });
          });
        }
      }
    }
  }
  std::sort(out.begin(), out.end(), [](const ClusterFit& a, const ClusterFit& b) {
    return a.count != b.count ? a.count > b.count : a.chi2 < b.chi2;
  });
  if (static_cast<int>(out.size()) > o_.cluster_candidates) out.resize(o_.cluster_candidates);
  return out;
}

std::optional<AnyPoseSearch::ClusterFit> AnyPoseSearch::Complete(int c,
                                                                 std::vector<int> point) const {
  const SubjectShape::Cluster& cl = s_.clusters[c];
  const int k = static_cast<int>(cl.markers.size());
  ClusterFit fit;
  fit.cluster = c;
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<int> idx;
    for (int q = 0; q < k; ++q) {
      if (point[q] >= 0) idx.push_back(q);
    }
    Eigen::Matrix3Xd from(3, idx.size()), to(3, idx.size());
    for (size_t q = 0; q < idx.size(); ++q) {
      from.col(q) = cl.shape[idx[q]];
      to.col(q) = pts_[point[idx[q]]];
    }
    const Eigen::Matrix4d t = RigidFit(from, to);
    fit.r = t.topLeftCorner<3, 3>();
    fit.t = t.topRightCorner<3, 1>();
    if (pass == 1 || static_cast<int>(idx.size()) == k) break;
    bool added = false;
    for (int q = 0; q < k; ++q) {
      if (point[q] >= 0) continue;
      const Eigen::Vector3d predicted = fit.r * cl.shape[q] + fit.t;
      int best = -1;
      double best_d = o_.cluster_gate_m;
      for (int i = 0; i < np_; ++i) {
        const double d = (pts_[i] - predicted).norm();
        if (d < best_d && std::find(point.begin(), point.end(), i) == point.end()) {
          best = i;
          best_d = d;
        }
      }
      if (best >= 0) {
        point[q] = best;
        added = true;
      }
    }
    if (!added) break;
  }
  for (int q = 0; q < k; ++q) {
    if (point[q] < 0) continue;
    const double e = (pts_[point[q]] - (fit.r * cl.shape[q] + fit.t)).norm();
    if (e > o_.cluster_gate_m) return std::nullopt;
    fit.sq_sum += e * e;
    ++fit.count;
  }
  if (std::sqrt(fit.sq_sum / fit.count) > o_.max_cluster_rms_m) return std::nullopt;
  fit.chi2 = fit.sq_sum / (o_.noise_floor_m * o_.noise_floor_m);
  fit.point = std::move(point);
  return fit;
}

void AnyPoseSearch::Combine(const std::vector<std::vector<ClusterFit>>& fits, int c,
                            std::vector<const ClusterFit*>* chosen,
                            std::vector<Combination>* out) const {
  const int nc = static_cast<int>(fits.size());
  if (c == nc) {
    Combination combo;
    combo.fits = *chosen;
    for (const ClusterFit* f : *chosen) {
      if (f == nullptr) continue;
      combo.count += f->count;
      combo.penalty += f->chi2;
    }
    // Every two fitted clusters must agree with what was learned: a left/right-swapped twin
    // (the coplanar pelvis fits upside down) is turned ~180 deg against the others, and a
    // chance triangle (the head's three markers) lies far from where the head was.
    for (int a = 0; a < nc; ++a) {
      if ((*chosen)[a] == nullptr) continue;
      for (int b = a + 1; b < nc; ++b) {
        if ((*chosen)[b] == nullptr || s_.relative_rotation_rms(a, b) < 0) continue;
        const Eigen::Matrix3d rel = (*chosen)[a]->r.transpose() * (*chosen)[b]->r;
        const double dev = RotationAngleRad(s_.relative_rotation[a * nc + b].transpose() * rel);
        if (dev > o_.max_relative_rotation_rad) return;
        const double apart = ((*chosen)[a]->t - (*chosen)[b]->t).norm();
        if (std::abs(apart - s_.centroid_distance(a, b)) > o_.max_cluster_distance_change_m) return;
        combo.penalty +=
            std::pow(dev / (s_.relative_rotation_rms(a, b) + o_.rotation_floor_rad), 2);
      }
    }
    out->push_back(std::move(combo));
    return;
  }
  (*chosen)[c] = nullptr;
  Combine(fits, c + 1, chosen, out);
  for (const ClusterFit& f : fits[c]) {
    bool clash = false;
    for (int a = 0; a < c && !clash; ++a) {
      if ((*chosen)[a] == nullptr) continue;
      for (int p : f.point) {
        if (p >= 0 && std::find((*chosen)[a]->point.begin(), (*chosen)[a]->point.end(), p) !=
                          (*chosen)[a]->point.end()) {
          clash = true;
        }
      }
    }
    if (clash) continue;
    (*chosen)[c] = &f;
    Combine(fits, c + 1, chosen, out);
  }
  (*chosen)[c] = nullptr;
}

AnyPoseSearch::Labeling AnyPoseSearch::LabelRest(const Combination& combo) {
  const int nc = static_cast<int>(s_.clusters.size());
  Labeling base;
  base.point_of_marker.assign(nm_, -1);
  for (int c = 0; c < nc; ++c) {
    const ClusterFit* f = combo.fits[c];
    if (f == nullptr) continue;
    for (size_t q = 0; q < f->point.size(); ++q) {
      if (f->point[q] >= 0) base.point_of_marker[s_.clusters[c].markers[q]] = f->point[q];
    }
    base.sq_sum += f->sq_sum;
    base.terms += f->count;
  }
  base.count = combo.count;
  base.cost = combo.penalty;
  fits_ = combo.fits;
  PlacePairs(&base);
  fixed_ = base.point_of_marker;
  can_bridge_.assign(nm_, 0);
  for (int m = 0; m < nm_; ++m) can_bridge_[m] = fixed_[m] < 0 && CanBridge(m);
  // Chains: the unlabeled markers joined by steady pairs.
  std::vector<int> chain_of(nm_, -1);
  std::vector<std::vector<int>> chains;
  for (int m = 0; m < nm_; ++m) {
    if (fixed_[m] >= 0 || chain_of[m] >= 0) continue;
    std::vector<int> members{m};
    chain_of[m] = static_cast<int>(chains.size());
    for (size_t q = 0; q < members.size(); ++q) {
      for (int b : steady_[members[q]]) {
        if (fixed_[b] < 0 && chain_of[b] < 0) {
          chain_of[b] = chain_of[m];
          members.push_back(b);
        }
      }
    }
    // Search order: the markers held by what is labeled first, then along the chain.
    std::stable_sort(members.begin(), members.end(),
                     [&](int a, int b) { return AnchorCount(a) > AnchorCount(b); });
    chains.push_back(OrderAlongChain(members));
  }
  // Each chain searched on its own with every point free; then one labeling per chain with
  // no point used twice (so that a chain cannot take another's points unnoticed).
  std::vector<std::vector<Labeling>> leaves;
  for (const std::vector<int>& chain : chains) {
    if (std::none_of(chain.begin(), chain.end(), [&](int m) { return AnchorCount(m) > 0; }))
      continue;
    leaves.push_back(SearchChain(chain));
  }
  std::vector<Labeling> joint;
  JoinChains(leaves, 0, base, &joint);
  std::optional<Labeling> best = Resolve(joint);
  return best ? *best : base;
}

void AnyPoseSearch::PlacePairs(Labeling* base) const {
  const int nc = static_cast<int>(s_.clusters.size());
  std::vector<uint8_t> used(np_, 0);
  for (int p : base->point_of_marker) {
    if (p >= 0) used[p] = 1;
  }
  for (int c = 0; c < nc; ++c) {
    if (fits_[c] != nullptr) continue;
    const SubjectShape::Cluster& cl = s_.clusters[c];
    // The orientations the fitted clusters predict for this one (world_from_cluster).
    std::vector<int> refs;
    std::vector<Eigen::Matrix3d> predicted;  // (refs)
    Eigen::Matrix3d predicted_sum = Eigen::Matrix3d::Zero();
    for (int a = 0; a < nc; ++a) {
      if (fits_[a] == nullptr || s_.relative_rotation_rms(a, c) < 0) continue;
      refs.push_back(a);
      predicted.push_back(fits_[a]->r * s_.relative_rotation[a * nc + c]);
      predicted_sum += predicted.back();
    }
    if (refs.empty()) continue;
    struct Hypothesis {
      int mu, mv, pu, pv;
      double penalty;
    };
    std::vector<Hypothesis> found;
    const int k = static_cast<int>(cl.markers.size());
    for (int u = 0; u < k; ++u) {
      for (int v = u + 1; v < k; ++v) {
        const int mu = cl.markers[u], mv = cl.markers[v];
        const Eigen::Vector3d model = cl.shape[v] - cl.shape[u];
        for (int i = 0; i < np_; ++i) {
          if (used[i]) continue;
          ForNeighbours(i, model.norm(), Gate(mu, mv), [&](int j) {
            if (used[j] || found.size() > 1) return;  // two ways: ambiguous
            const Eigen::Vector3d seen = (pts_[j] - pts_[i]).normalized();
            const Eigen::Matrix3d r0 =
                Eigen::Quaterniond::FromTwoVectors(model.normalized(), seen).toRotationMatrix();
            // The turn about `seen` that brings r0 nearest the predicted orientations.
            const Eigen::Matrix3d m = r0 * predicted_sum.transpose();
            Eigen::Matrix3d cross;
            cross << 0, -seen.z(), seen.y(), seen.z(), 0, -seen.x(), -seen.y(), seen.x(), 0;
            const double theta = std::atan2((cross * m).trace(), m.trace() - seen.dot(m * seen));
            const Eigen::Matrix3d r = Eigen::AngleAxisd(theta, seen).toRotationMatrix() * r0;
            const Eigen::Vector3d centroid = pts_[i] - r * cl.shape[u];
            double penalty = 0;
            for (size_t q = 0; q < refs.size(); ++q) {
              const int a = refs[q];
              const double dev = RotationAngleRad(predicted[q].transpose() * r);
              const double apart = (centroid - fits_[a]->t).norm();
              if (dev > o_.max_relative_rotation_rad ||
                  std::abs(apart - s_.centroid_distance(a, c)) > o_.max_cluster_distance_change_m) {
                return;
              }
              penalty +=
                  std::pow(dev / (s_.relative_rotation_rms(a, c) + o_.rotation_floor_rad), 2);
            }
            found.push_back({mu, mv, i, j, penalty});
          });
        }
      }
    }
    if (found.size() != 1) continue;
    base->point_of_marker[found[0].mu] = found[0].pu;
    base->point_of_marker[found[0].mv] = found[0].pv;
    used[found[0].pu] = used[found[0].pv] = 1;
    base->count += 2;
    base->cost += found[0].penalty;
  }
}

int AnyPoseSearch::AnchorCount(int m) const {
  int k = 0;
  for (int pv : pivots_of_[m]) k += fits_[s_.pivots[pv].cluster] != nullptr;
  for (int b : steady_[m]) k += fixed_[b] >= 0;
  return k;
}

std::vector<int> AnyPoseSearch::OrderAlongChain(const std::vector<int>& members) const {
  std::vector<int> order;
  std::vector<uint8_t> done(nm_, 0);
  for (int start : members) {
    if (done[start]) continue;
    std::vector<int> queue{start};
    done[start] = 1;
    for (size_t q = 0; q < queue.size(); ++q) {
      order.push_back(queue[q]);
      for (int b : steady_[queue[q]]) {
        if (!done[b] && std::find(members.begin(), members.end(), b) != members.end()) {
          done[b] = 1;
          queue.push_back(b);
        }
      }
    }
  }
  return order;
}

Eigen::Vector3d AnyPoseSearch::PivotCentre(int pv) const {
  const SubjectShape::Pivot& p = s_.pivots[pv];
  const ClusterFit* f = fits_[p.cluster];
  return f->r * p.centre + f->t;
}

std::vector<AnyPoseSearch::Constraint> AnyPoseSearch::ConstraintsOf(
    int m, const std::vector<int>& assigned) const {
  std::vector<Constraint> out;
  for (int pv : pivots_of_[m]) {
    if (fits_[s_.pivots[pv].cluster] != nullptr)
      out.push_back({PivotCentre(pv), s_.pivots[pv].radius, PivotSigma(pv)});
  }
  for (int b : steady_[m]) {
    if (assigned[b] >= 0) out.push_back({pts_[assigned[b]], s_.distance_mean(m, b), Sigma(m, b)});
  }
  return out;
}

bool AnyPoseSearch::HandednessHolds(int m, const std::vector<int>& assigned) const {
  for (const SubjectShape::Handedness& h : s_.handedness) {
    if (h.a != m && h.b != m) continue;
    const SubjectShape::Pivot& pv = s_.pivots[h.pivot];
    if (fits_[pv.cluster] == nullptr || assigned[h.a] < 0 || assigned[h.b] < 0 ||
        assigned[pv.marker] < 0)
      continue;
    const Eigen::Vector3d p = pts_[assigned[pv.marker]];
    Eigen::Matrix3d m3;
    m3 << pts_[assigned[h.a]] - p, pts_[assigned[h.b]] - p, PivotCentre(h.pivot) - p;
    const double det = m3.determinant();
    if (std::abs(det) >= o_.handedness_share * h.typical && det * h.sign < 0) return false;
  }
  return true;
}

bool AnyPoseSearch::CanBridge(int m) const {
  int k = static_cast<int>(steady_[m].size());
  for (int pv : pivots_of_[m]) k += fits_[s_.pivots[pv].cluster] != nullptr;
  for (int a : steady_[m]) {
    for (int b : steady_[m]) {
      if (a < b && std::abs(s_.distance_mean(m, a) - s_.distance_mean(m, b)) <= kTwinDistanceM)
        return false;
    }
  }
  return k >= 3;
}

double AnyPoseSearch::Bridge(int m, const std::vector<int>& assigned) const {
  const std::vector<Constraint> cons = ConstraintsOf(m, assigned);
  if (cons.size() < 3) return -1;
  // Trilateration on the first three spheres.
  const Eigen::Vector3d c0 = cons[0].from, c1 = cons[1].from, c2 = cons[2].from;
  const double d = (c1 - c0).norm();
  if (d < 1e-6) return -1;
  const Eigen::Vector3d ex = (c1 - c0) / d;
  const double i = ex.dot(c2 - c0);
  const Eigen::Vector3d off = c2 - c0 - i * ex;
  const double j = off.norm();
  if (j < 1e-3) return -1;  // the centres in a line: the place is a circle
  const Eigen::Vector3d ey = off / j, ez = ex.cross(ey);
  const double r0 = cons[0].distance, r1 = cons[1].distance, r2 = cons[2].distance;
  const double x = (r0 * r0 - r1 * r1 + d * d) / (2 * d);
  const double y = (r0 * r0 - r2 * r2 + i * i + j * j) / (2 * j) - i * x / j;
  const double z = std::sqrt(std::max(0.0, r0 * r0 - x * x - y * y));
  double best = -1;
  for (const double side : {1.0, -1.0}) {
    Eigen::Vector3d a = c0 + x * ex + y * ey + side * z * ez;
    // Gauss-Newton, damped (the two places merge where the spheres barely meet).
    for (int it = 0; it < 8; ++it) {
      Eigen::Matrix3d jtj = Eigen::Matrix3d::Identity() * 1e-9;
      Eigen::Vector3d jte = Eigen::Vector3d::Zero();
      for (const Constraint& c : cons) {
        const Eigen::Vector3d v = a - c.from;
        const double n = std::max(v.norm(), 1e-9);
        const Eigen::Vector3d g = v / (n * c.sigma);
        const double e = (n - c.distance) / c.sigma;
        jtj += g * g.transpose();
        jte += g * e;
      }
      a -= jtj.ldlt().solve(jte);
    }
    double chi2 = 0;
    bool ok = true;
    for (const Constraint& c : cons) {
      const double e = ((a - c.from).norm() - c.distance) / c.sigma;
      ok = ok && std::abs(e) <= o_.gate_sigmas;
      chi2 += e * e;
    }
    if (ok && (best < 0 || chi2 < best)) best = chi2;
  }
  return best;
}

std::vector<AnyPoseSearch::Labeling> AnyPoseSearch::SearchChain(const std::vector<int>& chain) {
  std::vector<int> assigned = fixed_;
  std::vector<uint8_t> used(np_, 0);
  for (int p : fixed_) {
    if (p >= 0) used[p] = 1;
  }
  std::vector<Labeling> leaves;
  int nodes = 0;
  std::vector<uint8_t> had_candidates(chain.size(), 0);  // on the path searched
  std::function<void(size_t)> dfs = [&](size_t q) {
    if (++nodes > kMaxSearchNodes) return;
    if (q == chain.size()) {
      leaves.push_back(Evaluate(chain, assigned));
      return;
    }
    const int m = chain[q];
    std::vector<Constraint> cons = ConstraintsOf(m, assigned);
    // A marker none of whose partners has a point yet may hang from one left without a point
    // that is itself held: the heel through the hidden ankle marker, from the knee. Its
    // candidates lie within reach of what holds the hidden partner; Evaluate keeps them only
    // where the hidden marker can be placed (Bridge). Only a partner that had no candidate
    // counts as hidden (else every partner left out would double the search).
    std::vector<Constraint> reach;
    had_candidates[q] = 0;
    if (cons.empty()) {
      for (size_t r = 0; r < q; ++r) {
        const int x = chain[r];
        if (assigned[x] >= 0 || had_candidates[r] || !IsSteady(m, x) || !can_bridge_[x]) continue;
        for (const Constraint& c : ConstraintsOf(x, assigned)) {
          reach.push_back({c.from, c.distance, c.sigma + Sigma(m, x)});
          reach.back().reach = s_.distance_mean(m, x);
        }
      }
    }
    if (!cons.empty() || !reach.empty()) {
      std::vector<std::pair<double, int>> cands;
      // Candidates from the first distance's shell in the sorted table when it is a point's.
      for (int i = 0; i < np_; ++i) {
        if (used[i]) continue;
        double cost = 0;
        bool ok = true;
        for (const Constraint& c : cons) {
          const double e = ((pts_[i] - c.from).norm() - c.distance) / c.sigma;
          if (std::abs(e) > o_.gate_sigmas) {
            ok = false;
            break;
          }
          cost += e * e;
        }
        for (const Constraint& c : reach) {
          const double d = (pts_[i] - c.from).norm(), g = o_.gate_sigmas * c.sigma;
          ok = ok && d <= c.distance + c.reach + g && d >= std::abs(c.distance - c.reach) - g;
        }
        if (ok) cands.push_back({cost, i});
      }
      std::sort(cands.begin(), cands.end());
      had_candidates[q] = !cands.empty();
      for (const auto& [cost, i] : cands) {
        assigned[m] = i;
        if (HandednessHolds(m, assigned)) {
          used[i] = 1;
          dfs(q + 1);
          used[i] = 0;
        }
        assigned[m] = -1;
      }
    }
    dfs(q + 1);
  };
  dfs(0);
  std::sort(leaves.begin(), leaves.end(),
            [](const Labeling& a, const Labeling& b) { return Better(a, b); });
  std::vector<Labeling> kept;
  for (Labeling& l : leaves) {
    if (static_cast<int>(kept.size()) >= kLeavesPerChain) break;
    if (std::none_of(kept.begin(), kept.end(),
                     [&](const Labeling& k) { return k.point_of_marker == l.point_of_marker; })) {
      kept.push_back(std::move(l));
    }
  }
  Labeling none;
  none.point_of_marker.assign(nm_, -1);
  kept.push_back(none);
  return kept;
}

AnyPoseSearch::Labeling AnyPoseSearch::Evaluate(const std::vector<int>& chain,
                                                std::vector<int> assigned) const {
  // A hidden chain marker that three or more distances place (Bridge) holds each partner it
  // has a distance to, as a seen one would.
  std::vector<double> bridge(nm_, -1);
  auto place_hidden = [&] {
    for (int m : chain) bridge[m] = assigned[m] < 0 && can_bridge_[m] ? Bridge(m, assigned) : -1;
  };
  place_hidden();
  auto support = [&](int m) {
    int k = 0;
    for (int pv : pivots_of_[m]) k += fits_[s_.pivots[pv].cluster] != nullptr;
    for (int b : steady_[m]) k += assigned[b] >= 0 || bridge[b] >= 0;
    return k;
  };
  // A marker held by one distance is a point on a shell, which a ghost (or another marker,
  // when the right one is missing) falls into too easily; it keeps its point only as a short
  // leaf (the toe on the ankle: a small shell) on a marker held by two or more. Dropped in
  // turn, as dropping one weakens others.
  auto held = [&](int m) {
    const int k = support(m);
    if (k >= kMinSupport) return true;
    if (k != 1) return false;
    for (int b : steady_[m]) {
      if (assigned[b] >= 0 && s_.distance_mean(m, b) <= kMaxLeafDistanceM &&
          (fixed_[b] >= 0 || support(b) >= kMinSupport)) {
        return true;
      }
    }
    return false;
  };
  for (bool changed = true; changed;) {
    changed = false;
    for (int m : chain) {
      if (assigned[m] >= 0 && !held(m)) {
        assigned[m] = -1;
        changed = true;
      }
    }
    if (changed) place_hidden();
  }
  Labeling l;
  l.point_of_marker.assign(nm_, -1);
  for (int m : chain) {
    if (assigned[m] < 0) {
      if (bridge[m] > 0) l.cost += bridge[m];
      continue;
    }
    l.point_of_marker[m] = assigned[m];
    ++l.count;
    for (int pv : pivots_of_[m]) {
      if (fits_[s_.pivots[pv].cluster] == nullptr) continue;
      const double e = (pts_[assigned[m]] - PivotCentre(pv)).norm() - s_.pivots[pv].radius;
      l.cost += std::pow(e / PivotSigma(pv), 2);
      l.sq_sum += e * e;
      ++l.terms;
    }
    for (int b : steady_[m]) {
      // Pairs inside the chain counted once; pairs to the clusters' markers every time.
      if (assigned[b] < 0 || (fixed_[b] < 0 && b < m)) continue;
      const double e = (pts_[assigned[m]] - pts_[assigned[b]]).norm() - s_.distance_mean(m, b);
      l.cost += std::pow(e / Sigma(m, b), 2);
      l.sq_sum += e * e;
      ++l.terms;
    }
  }
  return l;
}

void AnyPoseSearch::JoinChains(const std::vector<std::vector<Labeling>>& leaves, size_t c,
                               const Labeling& acc, std::vector<Labeling>* out) const {
  if (out->size() > 4096) return;
  if (c == leaves.size()) {
    out->push_back(acc);
    return;
  }
  for (const Labeling& l : leaves[c]) {
    bool clash = false;
    for (int m = 0; m < nm_ && !clash; ++m) {
      if (l.point_of_marker[m] < 0) continue;
      clash = std::find(acc.point_of_marker.begin(), acc.point_of_marker.end(),
                        l.point_of_marker[m]) != acc.point_of_marker.end();
    }
    if (clash) continue;
    Labeling next = acc;
    for (int m = 0; m < nm_; ++m) {
      if (l.point_of_marker[m] >= 0) next.point_of_marker[m] = l.point_of_marker[m];
    }
    next.count += l.count;
    next.cost += l.cost;
    next.sq_sum += l.sq_sum;
    next.terms += l.terms;
    JoinChains(leaves, c + 1, next, out);
  }
}

bool AnyPoseSearch::Better(const Labeling& a, const Labeling& b) {
  return a.count != b.count ? a.count > b.count : a.cost < b.cost;
}

std::optional<AnyPoseSearch::Labeling> AnyPoseSearch::Resolve(
    const std::vector<Labeling>& all) const {
  if (all.empty()) return std::nullopt;
  const Labeling* best = &all[0];
  for (const Labeling& l : all) {
    if (Better(l, *best)) best = &l;
  }
  Labeling out = *best;
  for (const Labeling& l : all) {
    if (&l == best || l.count < best->count || l.cost > best->cost + o_.ambiguity_margin) continue;
    for (int m = 0; m < nm_; ++m) {
      if (out.point_of_marker[m] >= 0 && l.point_of_marker[m] != out.point_of_marker[m]) {
        out.point_of_marker[m] = -1;
        --out.count;
      }
    }
  }
  return out;
}

}  // namespace mocap::recon

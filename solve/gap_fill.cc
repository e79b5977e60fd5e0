#include "solve/gap_fill.h"

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>

#include "core/sphere_fit.h"

namespace mocap::solve {
namespace {

using Eigen::Vector3d;
using io::MarkerRecording;
using io::MarkerSampleState;

constexpr double kNearnessPerM = 0.005;   // ranks donors: 5 mm of spread per metre of distance
constexpr double kMinSpanM = 0.02;        // three donors spanning less than this across: a line
constexpr double kFloorM = 0.001;         // a donor's spread counts at least this (noise)
constexpr double kMaxPivotRadiusM = 1.0;  // a pivot farther than this from the marker: none
constexpr double kPivotRidge = 1e-4;      // the pull of a pivot's centre towards its cluster
constexpr double kMinAccelerationSigmaM = 1e-5;  // per frame^2 (a marker standing still)
constexpr int kGapIterations = 10;
constexpr size_t kTakeSample = 500;  // frames of the take a donor's or pivot's hold is judged on
constexpr double kCauchySigmas = 3;  // a distance this many spreads off starts losing its pull
constexpr double kGuideCheckSpreads = 2;  // a distance broken by more makes the guide less sure

bool Seen(const MarkerRecording& rec, size_t f, int m) {
  return rec.frames[f].markers[m].state != MarkerSampleState::kMissing;
}
const Vector3d& At(const MarkerRecording& rec, size_t f, int m) {
  return rec.frames[f].markers[m].position_m;
}

struct Donor {
  int marker = 0;
  double spread = 0, mean = 0;
};

// Steadiest (then nearest) first.
void SortDonors(std::vector<Donor>* donors) {
  auto rank = [](const Donor& k) { return k.spread + kNearnessPerM * k.mean; };
  std::sort(donors->begin(), donors->end(),
            [&](const Donor& a, const Donor& b) { return rank(a) < rank(b); });
}

// The candidates' distance to m over the frames of `window` where both are seen, steadiest
// (then nearest) first; those seen in fewer than five frames left out.
std::vector<Donor> RankDonors(const MarkerRecording& rec, int m, const std::vector<int>& candidates,
                              const std::vector<size_t>& window) {
  std::vector<Donor> out;
  for (int d : candidates) {
    if (d == m) continue;
    double sum = 0, sum2 = 0;
    int count = 0;
    for (size_t f : window) {
      if (!Seen(rec, f, m) || !Seen(rec, f, d)) continue;
      const double dist = (At(rec, f, m) - At(rec, f, d)).norm();
      sum += dist;
      sum2 += dist * dist;
      ++count;
    }
    if (count < 5) continue;
    const double mean = sum / count;
    out.push_back({d, std::sqrt(std::max(0.0, sum2 / count - mean * mean)), mean});
  }
  SortDonors(&out);
  return out;
}

double DonorWeight(const Donor& d) { return 1.0 / (d.spread * d.spread + kFloorM * kFloorM); }

// The rigid motion that best takes `from` to `to` (columns), each pair weighed by `w` (Kabsch);
// false when the points are too near a line to fix a rotation.
bool WeightedRigidFit(const Eigen::Matrix3Xd& from, const Eigen::Matrix3Xd& to,
                      const Eigen::VectorXd& w, Eigen::Matrix3d* rotation, Vector3d* translation) {
  const double total = w.sum();
  const Vector3d cf = from * w / total, ct = to * w / total;
  const Eigen::Matrix3Xd pf = from.colwise() - cf, pt = to.colwise() - ct;
  const Eigen::JacobiSVD<Eigen::Matrix3Xd> span(pf);
  if (span.singularValues()(1) / std::sqrt(static_cast<double>(from.cols())) < kMinSpanM / 2)
    return false;
  const Eigen::Matrix3d cov = pt * w.asDiagonal() * pf.transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1 : 1;
  *rotation = svd.matrixU() * d * svd.matrixV().transpose();
  *translation = ct - *rotation * cf;
  return true;
}

// Marker m at frame f carried from the anchor frame (where it was seen) by the best-ranked
// donors seen at both (at most max_donors): rigidly, each weighed by its steadiness, so that a
// looser third donor only turns the two steady ones' axis. One or two donors, or donors in a
// line: their weighed mean shift. The first guess of the gap's solve.
std::optional<Vector3d> Carry(const MarkerRecording& rec, int m, size_t anchor, size_t f,
                              const std::vector<Donor>& donors, const GapFillOptions& options) {
  std::vector<const Donor*> use;
  for (const Donor& d : donors) {
    if (static_cast<int>(use.size()) >= options.max_donors) break;
    if (Seen(rec, anchor, d.marker) && Seen(rec, f, d.marker)) use.push_back(&d);
  }
  if (use.empty()) return std::nullopt;
  const Vector3d from_m = At(rec, anchor, m);
  Eigen::Matrix3Xd from(3, use.size()), to(3, use.size());
  Eigen::VectorXd w(use.size());
  for (size_t k = 0; k < use.size(); ++k) {
    from.col(k) = At(rec, anchor, use[k]->marker);
    to.col(k) = At(rec, f, use[k]->marker);
    w(k) = DonorWeight(*use[k]);
  }
  Eigen::Matrix3d rotation;
  Vector3d translation;
  Vector3d guess;
  if (use.size() >= 3 && WeightedRigidFit(from, to, w, &rotation, &translation)) {
    guess = rotation * from_m + translation;
  } else {
    guess = from_m + (to - from) * w / w.sum();
  }
  return guess;
}

// A distance the filled marker keeps in one frame of the gap: to a steady donor seen then, or
// to a pivot carried by its cluster.
struct DistanceTerm {
  size_t k = 0;  // frame within the gap
  Vector3d centre = Vector3d::Zero();
  double distance = 0, weight = 0;
  bool pull = false;  // a pull to `centre` itself (the guide's place), not a distance from it
};

// A point fixed to a rigid cluster (a segment's three or more markers) that the marker keeps a
// constant distance from: a joint centre (the knee marker's hip centre, on the pelvis).
struct Pivot {
  int cluster = -1;                    // index into the clusters
  Vector3d centre = Vector3d::Zero();  // in the cluster's own frame (ClusterPoses)
  double radius = 0, weight = 0;
};

// Each rigid cluster's pose in each frame, against its markers' places in the first frame that
// sees them all (or most), fitted once when first asked for: a pivot is carried into a frame by
// it, for every gap and for every frame of the take the pivot's hold is judged on, instead of a
// fit between two frames each time.
class ClusterPoses {
 public:
  ClusterPoses(const MarkerRecording& rec, const std::vector<std::vector<int>>& clusters)
      : rec_(rec), clusters_(clusters), templates_(clusters.size()), poses_(clusters.size()) {
    for (size_t c = 0; c < clusters.size(); ++c) {
      poses_[c].resize(rec.frames.size());
      templates_[c].assign(clusters[c].size(), Vector3d::Constant(std::nan("")));  // never seen
      size_t best = 0;
      for (size_t f = 0; f < rec.frames.size() && best < clusters[c].size(); ++f) {
        const std::vector<int> seen = SeenOf(c, f);
        if (seen.size() <= best) continue;
        best = seen.size();
        templates_[c].clear();
        for (int m : clusters[c]) {
          templates_[c].push_back(Seen(rec, f, m) ? At(rec, f, m)
                                                  : Vector3d::Constant(std::nan("")));
        }
      }
    }
  }

  // World from the cluster's frame at frame f; nullopt where fewer than three of its markers
  // (of those its template has) are seen.
  const std::optional<Eigen::Matrix4d>& Pose(int c, size_t f) {
    Cached& cached = poses_[c][f];
    if (cached.done) return cached.pose;
    cached.done = true;
    std::vector<int> use;
    for (size_t k = 0; k < clusters_[c].size(); ++k) {
      if (Seen(rec_, f, clusters_[c][k]) && templates_[c][k].allFinite())
        use.push_back(static_cast<int>(k));
    }
    if (use.size() < 3) return cached.pose;
    Eigen::Matrix3Xd from(3, use.size()), to(3, use.size());
    for (size_t i = 0; i < use.size(); ++i) {
      from.col(i) = templates_[c][use[i]];
      to.col(i) = At(rec_, f, clusters_[c][use[i]]);
    }
    cached.pose = Eigen::umeyama(from, to, /*with_scaling=*/false);
    return cached.pose;
  }

  // The middle of cluster c's markers, in its frame.
  Vector3d Middle(int c) const {
    Vector3d sum = Vector3d::Zero();
    int count = 0;
    for (const Vector3d& p : templates_[c]) {
      if (!p.allFinite()) continue;
      sum += p;
      ++count;
    }
    return count > 0 ? Vector3d(sum / count) : sum;
  }

  // A point given in cluster c's frame, in the world at frame f.
  std::optional<Vector3d> Carry(int c, const Vector3d& local, size_t f) {
    const std::optional<Eigen::Matrix4d>& t = Pose(c, f);
    if (!t) return std::nullopt;
    return Vector3d(t->topLeftCorner<3, 3>() * local + t->topRightCorner<3, 1>());
  }

 private:
  struct Cached {
    bool done = false;
    std::optional<Eigen::Matrix4d> pose;
  };
  std::vector<int> SeenOf(size_t c, size_t f) const {
    std::vector<int> seen;
    for (int m : clusters_[c]) {
      if (Seen(rec_, f, m)) seen.push_back(m);
    }
    return seen;
  }

  const MarkerRecording& rec_;
  const std::vector<std::vector<int>>& clusters_;
  std::vector<std::vector<Vector3d>> templates_;  // per cluster, its markers' places (NaN: none)
  std::vector<std::vector<Cached>> poses_;        // [cluster][frame]
};

// Marker m's pivots: for each cluster without m, its path in the cluster's frame over `window`
// fitted by a sphere (|p - c|^2 = r^2 is linear in c and r^2 - |c|^2), kept when it fits within
// the steady spread.
std::vector<Pivot> FindPivots(const MarkerRecording& rec, int m,
                              const std::vector<std::vector<int>>& clusters,
                              const std::vector<size_t>& window, const GapFillOptions& options,
                              ClusterPoses* poses) {
  std::vector<Pivot> out;
  for (size_t c = 0; c < clusters.size(); ++c) {
    const std::vector<int>& cl = clusters[c];
    if (std::find(cl.begin(), cl.end(), m) != cl.end()) continue;
    std::vector<Vector3d> path;
    for (size_t f : window) {
      if (!Seen(rec, f, m)) continue;
      const std::optional<Eigen::Matrix4d>& t = poses->Pose(static_cast<int>(c), f);
      if (!t) continue;
      path.push_back(t->topLeftCorner<3, 3>().transpose() *
                     (At(rec, f, m) - t->topRightCorner<3, 1>()));
    }
    if (path.size() < 20) continue;
    // A swing in one plane (a hip's in a walk) leaves the centre free: pulled towards the cluster.
    const std::optional<FittedSphere> sphere =
        FitSphere(path, poses->Middle(static_cast<int>(c)), kPivotRidge);
    if (!sphere || sphere->rms > options.steady_spread_m || sphere->radius > kMaxPivotRadiusM)
      continue;
    out.push_back({static_cast<int>(c), sphere->centre, sphere->radius,
                   1.0 / (sphere->rms * sphere->rms + kFloorM * kFloorM)});
  }
  return out;
}

// The marker's own frame-to-frame acceleration over `window` (RMS of the second difference, m
// per frame^2), against marker `reference` (-1: in the room): how much its path may bend.
double AccelerationSigma(const MarkerRecording& rec, int m, int reference,
                         const std::vector<size_t>& window) {
  auto relative = [&](size_t f) {
    return Vector3d(At(rec, f, m) - (reference >= 0 ? At(rec, f, reference) : Vector3d::Zero()));
  };
  auto seen = [&](size_t f) {
    return Seen(rec, f, m) && (reference < 0 || Seen(rec, f, reference));
  };
  double sum = 0;
  int count = 0;
  for (size_t f : window) {
    if (f == 0 || f + 1 >= rec.frames.size() || !seen(f - 1) || !seen(f) || !seen(f + 1)) continue;
    sum += (relative(f - 1) - 2 * relative(f) + relative(f + 1)).squaredNorm();
    ++count;
  }
  return std::max(kMinAccelerationSigmaM, count > 0 ? std::sqrt(sum / count) : 0.0);
}

// The best-ranked steady donor seen in every frame from `first` to `last`, or -1.
int ReferenceDonor(const MarkerRecording& rec, const std::vector<Donor>& donors, int64_t first,
                   int64_t last, const GapFillOptions& options) {
  for (const Donor& d : donors) {
    if (d.spread > options.steady_spread_m) break;
    bool all = true;
    for (int64_t f = first; f <= last && all; ++f)
      all = Seen(rec, static_cast<size_t>(f), d.marker);
    if (all) return d.marker;
  }
  return -1;
}

// The gap's path x_0..x_{L-1} that bends least (second differences weighed by the marker's own
// acceleration) between the fixed frames around it and keeps the distances, by Gauss-Newton
// from `guess`. Distances are weighed robustly (Cauchy: a donor or pivot that does not hold in
// some frames, several spreads off, loses its pull there instead of dragging the path), and a
// step that does not lower the cost is halved. `before`/`after`: up to two fixed positions
// each side, in time order.
class GapPath {
 public:
  // `frame_of_reference`: per position of the whole run (fixed frames included), the point the
  // path's bending is measured against (a donor seen throughout: the toe bends little against
  // the ankle, a lot in the room); zeros for none.
  GapPath(std::vector<Vector3d> before, std::vector<Vector3d> after,
          const std::vector<DistanceTerm>& terms, std::vector<Vector3d> frame_of_reference,
          double acceleration_sigma)
      : before_(std::move(before)),
        after_(std::move(after)),
        terms_(terms),
        reference_(std::move(frame_of_reference)),
        ws_(1.0 / (acceleration_sigma * acceleration_sigma)) {}

  // Plain least squares first (from a rough guess every distance is off by centimetres, and
  // robust weights would let the spline win), then robust from there.
  std::vector<Vector3d> Solve(std::vector<Vector3d> x) const {
    return Minimize(Minimize(std::move(x), false), true);
  }

 private:
  std::vector<Vector3d> Minimize(std::vector<Vector3d> x, bool robust) const {
    double cost = Cost(x, robust);
    for (int it = 0; it < kGapIterations; ++it) {
      const std::optional<Eigen::VectorXd> step = Step(x, robust);
      if (!step) break;
      double scale = 1;
      std::vector<Vector3d> next;
      double next_cost = cost;
      for (int halvings = 0; halvings < 12; ++halvings, scale /= 2) {
        next = x;
        for (size_t k = 0; k < x.size(); ++k) next[k] += scale * step->segment<3>(3 * k);
        next_cost = Cost(next, robust);
        if (next_cost <= cost) break;
      }
      if (!(next_cost <= cost)) break;
      const double moved = scale * step->cwiseAbs().maxCoeff();
      x = std::move(next);
      cost = next_cost;
      if (moved < 1e-7) break;
    }
    return x;
  }

  int Lead() const { return static_cast<int>(before_.size()); }
  // Position i of the whole run (fixed frames included), and the unknown's index or -1.
  Vector3d At(const std::vector<Vector3d>& x, int i) const {
    const int n = static_cast<int>(x.size());
    const Vector3d& p = i < Lead()       ? before_[i]
                        : i < Lead() + n ? x[i - Lead()]
                                         : after_[i - Lead() - n];
    return p - reference_[i];
  }
  int Unknown(int i, int n) const { return i >= Lead() && i < Lead() + n ? i - Lead() : -1; }
  int Total(int n) const { return Lead() + n + static_cast<int>(after_.size()); }

  // A distance term's robust weight at squared misfit r2 (m^2).
  static double Robust(double weight, double r2) {
    return weight / (1 + weight * r2 / (kCauchySigmas * kCauchySigmas));
  }

  double Cost(const std::vector<Vector3d>& x, bool robust) const {
    const int n = static_cast<int>(x.size());
    double c = 0;
    for (int i = 1; i + 1 < Total(n); ++i) {
      if (Unknown(i - 1, n) < 0 && Unknown(i, n) < 0 && Unknown(i + 1, n) < 0) continue;
      c += ws_ * (At(x, i - 1) - 2 * At(x, i) + At(x, i + 1)).squaredNorm();
    }
    for (const DistanceTerm& t : terms_) {
      const double r =
          t.pull ? (x[t.k] - t.centre).norm() : (x[t.k] - t.centre).norm() - t.distance;
      c += robust ? kCauchySigmas * kCauchySigmas *
                        std::log1p(t.weight * r * r / (kCauchySigmas * kCauchySigmas))
                  : t.weight * r * r;
    }
    return c;
  }

  // The Gauss-Newton step (robust weights at x); nullopt when the system cannot be solved.
  std::optional<Eigen::VectorXd> Step(const std::vector<Vector3d>& x, bool robust) const {
    const int n = static_cast<int>(x.size());
    std::vector<Eigen::Triplet<double>> h;
    Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * n);
    auto add_block = [&](int r, int c, const Eigen::Matrix3d& b) {
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) {
          if (b(i, j) != 0) h.emplace_back(3 * r + i, 3 * c + j, b(i, j));
        }
      }
    };
    const double coef[3] = {1, -2, 1};
    for (int i = 1; i + 1 < Total(n); ++i) {
      const int idx[3] = {Unknown(i - 1, n), Unknown(i, n), Unknown(i + 1, n)};
      if (idx[0] < 0 && idx[1] < 0 && idx[2] < 0) continue;
      const Vector3d r = At(x, i - 1) - 2 * At(x, i) + At(x, i + 1);
      for (int a = 0; a < 3; ++a) {
        if (idx[a] < 0) continue;
        g.segment<3>(3 * idx[a]) += ws_ * coef[a] * r;
        for (int b = 0; b < 3; ++b) {
          if (idx[b] >= 0)
            add_block(idx[a], idx[b], ws_ * coef[a] * coef[b] * Eigen::Matrix3d::Identity());
        }
      }
    }
    for (const DistanceTerm& t : terms_) {
      const Vector3d d = x[t.k] - t.centre;
      if (t.pull) {
        const double w = robust ? Robust(t.weight, d.squaredNorm()) : t.weight;
        g.segment<3>(3 * t.k) += w * d;
        add_block(static_cast<int>(t.k), static_cast<int>(t.k), w * Eigen::Matrix3d::Identity());
        continue;
      }
      const double len = d.norm();
      if (len < 1e-9) continue;
      const Vector3d j = d / len;
      const double r = len - t.distance;
      const double w = robust ? Robust(t.weight, r * r) : t.weight;
      g.segment<3>(3 * t.k) += w * r * j;
      add_block(static_cast<int>(t.k), static_cast<int>(t.k), w * j * j.transpose());
    }
    for (int k = 0; k < 3 * n; ++k) h.emplace_back(k, k, 1e-9);
    Eigen::SparseMatrix<double> hm(3 * n, 3 * n);
    hm.setFromTriplets(h.begin(), h.end());
    const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(hm);
    if (ldlt.info() != Eigen::Success) return std::nullopt;
    Eigen::VectorXd step = ldlt.solve(-g);
    if (!step.allFinite()) return std::nullopt;
    return step;
  }

  std::vector<Vector3d> before_, after_;
  const std::vector<DistanceTerm>& terms_;
  std::vector<Vector3d> reference_;
  double ws_;
};

// Frames [first, last] of the take, clamped.
void AddRange(int64_t first, int64_t last, size_t frames, std::vector<size_t>* out) {
  for (int64_t f = std::max<int64_t>(0, first); f <= last && f < static_cast<int64_t>(frames);
       ++f) {
    out->push_back(static_cast<size_t>(f));
  }
}

}  // namespace

std::string GapFillOptions::Validate() const {
  if (!(max_gap_s > 0)) return "max_gap_s must be positive";
  if (!(window_s > 0)) return "window_s must be positive";
  if (!(steady_spread_m > 0)) return "steady_spread_m must be positive";
  if (max_donors < 1) return "max_donors must be at least 1";
  return "";
}

namespace {

// At most kTakeSample frames spread evenly over a take of n.
std::vector<size_t> SampledFrames(size_t n) {
  std::vector<size_t> out;
  const size_t stride = std::max<size_t>(1, n / kTakeSample);
  for (size_t f = 0; f < n; f += stride) out.push_back(f);
  return out;
}

// How a distance behaves over the take: its spread, and how fast it changes (RMS per frame).
struct Hold {
  double spread = 0, rate = 0;
};

// The hold of |m - centre(f)| over the frames f, f + 1 of `take` where `centre` has a value.
template <typename Centre>
Hold HoldOverTheTake(const MarkerRecording& rec, int m, const std::vector<size_t>& take,
                     Centre centre) {
  double sum = 0, sum2 = 0, change2 = 0;
  int count = 0, changes = 0;
  for (size_t f : take) {
    if (f + 1 >= rec.frames.size() || !Seen(rec, f, m) || !Seen(rec, f + 1, m)) continue;
    const std::optional<Vector3d> c0 = centre(f), c1 = centre(f + 1);
    if (!c0 || !c1) continue;
    const double d0 = (At(rec, f, m) - *c0).norm(), d1 = (At(rec, f + 1, m) - *c1).norm();
    sum += d0;
    sum2 += d0 * d0;
    ++count;
    change2 += (d1 - d0) * (d1 - d0);
    ++changes;
  }
  if (count < 5) return {};
  const double mean = sum / count;
  return {std::sqrt(std::max(0.0, sum2 / count - mean * mean)), std::sqrt(change2 / changes)};
}

// A distance that held around a gap may not hold through it: one across a joint that hardly
// moved there (a straight knee: the ankle marker and the hip centre) changes elsewhere in the
// take, and the gap may be where it does. How far it can drift by the gap's middle, at the
// rate it changes over the take (at most its spread over the take), counts as spread too.
double SpreadThroughTheGap(double around, const Hold& take, int64_t length) {
  return std::max(around, std::min(take.spread, take.rate * 0.5 * static_cast<double>(length)));
}

// `holds`: each pair's hold over the take, as far as known (it does not depend on the gap).
std::vector<Donor> HeldThroughTheGap(const MarkerRecording& rec, int m, std::vector<Donor> donors,
                                     const std::vector<size_t>& take, int64_t length,
                                     const GapFillOptions& options,
                                     std::map<std::pair<int, int>, Hold>* holds) {
  for (Donor& d : donors) {
    if (d.spread > options.steady_spread_m) continue;
    const auto [it, added] = holds->try_emplace({m, d.marker});
    if (added) {
      it->second = HoldOverTheTake(rec, m, take, [&](size_t f) -> std::optional<Vector3d> {
        if (!Seen(rec, f, d.marker)) return std::nullopt;
        return At(rec, f, d.marker);
      });
    }
    d.spread = SpreadThroughTheGap(d.spread, it->second, length);
  }
  SortDonors(&donors);
  return donors;
}

std::vector<Pivot> HeldThroughTheGap(const MarkerRecording& rec, int m, std::vector<Pivot> pivots,
                                     const std::vector<size_t>& take, int64_t length,
                                     const GapFillOptions& options, ClusterPoses* poses) {
  std::erase_if(pivots, [&](Pivot& p) {
    const Hold hold = HoldOverTheTake(rec, m, take, [&](size_t f) -> std::optional<Vector3d> {
      return poses->Carry(p.cluster, p.centre, f);
    });
    const double spread = SpreadThroughTheGap(0, hold, length);
    p.weight = 1.0 / (1.0 / p.weight + spread * spread);
    return spread > options.steady_spread_m;
  });
  return pivots;
}

// Frame g's first guess: the rigid carries from both anchors blended linearly in time (one
// where the other is not), else the straight line between the anchors (or the one anchor).
Vector3d FirstGuess(const MarkerRecording& rec, int m, size_t a, size_t b, size_t g, bool has_a,
                    bool has_b, const std::vector<Donor>& donors, const GapFillOptions& options) {
  const std::optional<Vector3d> forward =
      has_a ? Carry(rec, m, a - 1, g, donors, options) : std::nullopt;
  const std::optional<Vector3d> backward =
      has_b ? Carry(rec, m, b + 1, g, donors, options) : std::nullopt;
  const double w =
      has_a && has_b ? static_cast<double>(g - (a - 1)) / static_cast<double>(b + 2 - a) : has_b;
  const Vector3d line = has_a && has_b ? (1 - w) * At(rec, a - 1, m) + w * At(rec, b + 1, m)
                                       : At(rec, has_a ? a - 1 : b + 1, m);
  const Vector3d f = forward.value_or(backward.value_or(line)), bw = backward.value_or(f);
  return (1 - w) * f + w * bw;
}

// Up to two frames where m is seen, just before (`step` -1) or after (+1) the gap, in time order.
std::vector<Vector3d> FixedFrames(const MarkerRecording& rec, int m, int64_t first, int step) {
  std::vector<Vector3d> out;
  for (int64_t f = first; out.size() < 2 && f >= 0 && f < static_cast<int64_t>(rec.frames.size());
       f += step) {
    if (!Seen(rec, static_cast<size_t>(f), m)) break;
    out.push_back(At(rec, static_cast<size_t>(f), m));
  }
  if (step < 0) std::reverse(out.begin(), out.end());
  return out;
}

// The guide's sigma in frame k of the gap: at least as far as its place breaks a distance the
// take holds there (beyond kGuideCheckSpreads of the distance's spread). A figure that fits the
// markers seen by turning a loose joint (its misfit to the subject) can put a marker millimetres
// from where it is while claiming half a millimetre; the donors and pivots know better there.
double GuideSigma(const Vector3d& place, double sigma, size_t k,
                  const std::vector<DistanceTerm>& terms) {
  for (const DistanceTerm& t : terms) {
    if (t.k != k || t.pull) continue;
    const double broken = std::abs((place - t.centre).norm() - t.distance);
    sigma = std::max(sigma, broken - kGuideCheckSpreads / std::sqrt(t.weight));
  }
  return sigma;
}

}  // namespace

GapFillReport FillGaps(const std::vector<int>& markers,
                       const std::vector<std::vector<int>>& clusters, const GapFillOptions& options,
                       MarkerRecording* rec, const FillGuide* guide) {
  GapFillReport report;
  const size_t n = rec->frames.size();
  const int64_t window = std::max<int64_t>(1, std::llround(options.window_s * rec->rate_hz));
  const int64_t max_gap = static_cast<int64_t>(std::floor(options.max_gap_s * rec->rate_hz));
  const std::vector<size_t> take = SampledFrames(n);
  std::map<std::pair<int, int>, Hold> donor_holds;
  ClusterPoses poses(*rec, clusters);
  // Fills are computed from the take as given, then written: a fill never carries another.
  struct Fill {
    size_t frame;
    int marker;
    Vector3d position;
  };
  std::vector<Fill> fills;
  for (int m : markers) {
    bool ever = false;
    for (size_t k = 0; k < n && !ever; ++k) ever = Seen(*rec, k, m);
    if (!ever) {
      report.never_seen.push_back(rec->labels[m]);
      report.left_samples += static_cast<int64_t>(n);
      continue;
    }
    for (size_t f = 0; f < n;) {
      if (Seen(*rec, f, m)) {
        ++f;
        continue;
      }
      const size_t a = f;
      while (f < n && !Seen(*rec, f, m)) ++f;
      const size_t b = f - 1;  // the gap: a..b
      ++report.gaps;
      const bool has_a = a > 0, has_b = f < n;
      const int64_t length = static_cast<int64_t>(b - a + 1);
      if (length > max_gap) {
        report.left_samples += length;
        continue;
      }
      std::vector<size_t> around;
      if (has_a)
        AddRange(static_cast<int64_t>(a) - 1 - window, static_cast<int64_t>(a) - 1, n, &around);
      if (has_b) AddRange(static_cast<int64_t>(f), static_cast<int64_t>(f) + window, n, &around);
      const std::vector<Donor> donors = HeldThroughTheGap(
          *rec, m, RankDonors(*rec, m, markers, around), take, length, options, &donor_holds);
      const std::vector<Pivot> pivots =
          HeldThroughTheGap(*rec, m, FindPivots(*rec, m, clusters, around, options, &poses), take,
                            length, options, &poses);
      std::vector<Vector3d> guess;
      std::vector<DistanceTerm> terms;
      for (size_t g = a; g <= b; ++g) {
        guess.push_back(FirstGuess(*rec, m, a, b, g, has_a, has_b, donors, options));
        for (const Donor& d : donors) {
          if (d.spread <= options.steady_spread_m && Seen(*rec, g, d.marker)) {
            terms.push_back({g - a, At(*rec, g, d.marker), d.mean, DonorWeight(d)});
          }
        }
        for (const Pivot& p : pivots) {
          const std::optional<Vector3d> centre = poses.Carry(p.cluster, p.centre, g);
          if (centre) terms.push_back({g - a, *centre, p.radius, p.weight});
        }
        if (guide && std::isfinite(guide->sigma_m[g][m]) && guide->position[g][m].allFinite()) {
          const double sigma =
              GuideSigma(guide->position[g][m], guide->sigma_m[g][m], g - a, terms);
          terms.push_back({g - a, guide->position[g][m], 0, 1 / (sigma * sigma), true});
        }
      }
      std::vector<Vector3d> before = FixedFrames(*rec, m, static_cast<int64_t>(a) - 1, -1);
      std::vector<Vector3d> after = FixedFrames(*rec, m, static_cast<int64_t>(f), +1);
      const int64_t run_first = static_cast<int64_t>(a) - static_cast<int64_t>(before.size());
      const int64_t run_last = static_cast<int64_t>(b) + static_cast<int64_t>(after.size());
      const int reference = ReferenceDonor(*rec, donors, run_first, run_last, options);
      std::vector<Vector3d> frame_of_reference;
      for (int64_t k = run_first; k <= run_last; ++k) {
        frame_of_reference.push_back(reference >= 0 ? At(*rec, static_cast<size_t>(k), reference)
                                                    : Vector3d::Zero());
      }
      const GapPath solver(std::move(before), std::move(after), terms,
                           std::move(frame_of_reference),
                           AccelerationSigma(*rec, m, reference, around));
      const std::vector<Vector3d> path = solver.Solve(std::move(guess));
      for (size_t k = 0; k < path.size(); ++k) {
        if (path[k].allFinite()) fills.push_back({a + k, m, path[k]});
      }
      report.filled_samples += static_cast<int64_t>(path.size());
      report.filled_gaps += 1;
    }
  }
  for (const Fill& fill : fills) {
    io::MarkerSample& s = rec->frames[fill.frame].markers[fill.marker];
    s = io::MarkerSample{};
    s.position_m = fill.position;
    s.state = MarkerSampleState::kFilled;
  }
  return report;
}

}  // namespace mocap::solve

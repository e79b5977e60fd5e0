#include "recon/rigid_body_tracker.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>

#include "core/error.h"
#include "recon/assignment.h"

namespace mocap::recon {
namespace {

// The prediction's markers, weighed in beside the seen ones: enough to set the turn about the
// line through two seen markers (or three nearly on a line), too little to move them.
constexpr double kPredictionWeight = 1e-3;
// A body missed for this long is still predicted (its markers hidden a moment), not looked for
// again from scratch.
constexpr double kCoastS = 0.05;
// The span of frames a body's velocity is measured over: four frames at 262 fps average the
// poses' noise fourfold and lag a 10 m/s^2 swing by 0.3 mm.
constexpr int64_t kVelocityFrames = 4;

std::string Mm(double m) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f mm", m * 1000);
  return text;
}

std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f s", s);
  return text;
}

int Seen(const std::vector<int>& point_of_marker) {
  return static_cast<int>(std::count_if(point_of_marker.begin(), point_of_marker.end(), [](int p) { return p >= 0; }));
}

bool ShareAPoint(const BodyMatch& a, const BodyMatch& b) {
  for (int p : a.point_of_marker)
    if (p >= 0 && std::find(b.point_of_marker.begin(), b.point_of_marker.end(), p) != b.point_of_marker.end())
      return true;
  return false;
}

// Every injective pairing of `bodies` with readings (as many pairs as the fewer of them), with
// its summed cost; calls `visit(pairing, cost)` with pairing[i] the reading of bodies[i] or -1.
template <class Visit>
void ForEachPairing(const Eigen::MatrixXd& cost, int row, std::vector<int>* pairing, std::vector<bool>* used,
                    int pairs_left, double sum, const Visit& visit) {
  const int rows = static_cast<int>(cost.rows()), cols = static_cast<int>(cost.cols());
  if (row == rows) {
    if (pairs_left == 0) visit(*pairing, sum);
    return;
  }
  if (pairs_left > 0)
    for (int c = 0; c < cols; ++c) {
      if ((*used)[c]) continue;
      (*used)[c] = true;
      (*pairing)[row] = c;
      ForEachPairing(cost, row + 1, pairing, used, pairs_left - 1, sum + cost(row, c), visit);
      (*used)[c] = false;
    }
  (*pairing)[row] = -1;
  if (rows - row - 1 >= pairs_left) ForEachPairing(cost, row + 1, pairing, used, pairs_left, sum, visit);
}

}  // namespace

const char* BodyStateName(BodyState state) {
  switch (state) {
    case BodyState::kTracked: return "tracked";
    case BodyState::kPredicted: return "predicted";
    case BodyState::kLost: return "lost";
    case BodyState::kAmbiguous: return "ambiguous";
  }
  return "?";
}

RigidBodyTracker::RigidBodyTracker(std::vector<RigidBodyDefinition> bodies, RigidBodyOptions options)
    : bodies_(std::move(bodies)), options_(options), history_(bodies_.size()) {
  std::set<std::string> names;
  for (const RigidBodyDefinition& body : bodies_) {
    ValidateRigidBody(body, options_);
    if (!names.insert(body.name).second) throw InputError("two rigid bodies are named '" + body.name + "'");
  }
  std::vector<bool> grouped(bodies_.size(), false);
  for (size_t a = 0; a < bodies_.size(); ++a) {
    if (grouped[a]) continue;
    layout_groups_.push_back({static_cast<int>(a)});
    for (size_t b = a + 1; b < bodies_.size(); ++b)
      if (!grouped[b] && SameLayout(bodies_[a], bodies_[b], options_)) {
        grouped[b] = true;
        layout_groups_.back().push_back(static_cast<int>(b));
      }
  }
}

std::optional<Rigid3d> RigidBodyTracker::Predict(int body, int64_t frame_id) const {
  const History& h = history_[body];
  if (h.empty() || frame_id - h.back().frame > std::max<int64_t>(1, std::lround(kCoastS * options_.fps)))
    return std::nullopt;
  const Placed& last = h.back();
  if (h.size() < 2) return last.pose;
  // The velocity over up to kVelocityFrames: a longer span averages the poses' noise, a shorter
  // one lags the body's acceleration less.
  const Placed* from = &h[h.size() - 2];
  for (const Placed& p : h)
    if (last.frame - p.frame <= kVelocityFrames && p.frame < last.frame) {
      from = &p;
      break;
    }
  const double ahead = static_cast<double>(frame_id - last.frame);
  const double span = static_cast<double>(last.frame - from->frame);
  const Eigen::AngleAxisd turn(last.pose.rotation * from->pose.rotation.conjugate());
  Rigid3d predicted;
  predicted.rotation = Eigen::Quaterniond(Eigen::AngleAxisd(turn.angle() * ahead / span, turn.axis())) * last.pose.rotation;
  predicted.translation = last.pose.translation + (last.pose.translation - from->pose.translation) * (ahead / span);
  return predicted;
}

std::vector<std::vector<int>> RigidBodyTracker::Associate(const std::vector<std::optional<Rigid3d>>& predicted,
                                                          const std::vector<Eigen::Vector3d>& points) const {
  std::vector<std::pair<int, int>> rows;  // (body, marker)
  std::vector<Eigen::Vector3d> places;
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (!predicted[b]) continue;
    for (size_t m = 0; m < bodies_[b].markers.size(); ++m) {
      rows.emplace_back(static_cast<int>(b), static_cast<int>(m));
      places.push_back(*predicted[b] * bodies_[b].markers[m]);
    }
  }
  std::vector<int> columns;  // the points within the gate of some predicted marker
  for (size_t p = 0; p < points.size(); ++p)
    for (const Eigen::Vector3d& place : places)
      if ((points[p] - place).norm() <= options_.gate_m) {
        columns.push_back(static_cast<int>(p));
        break;
      }
  std::vector<std::vector<int>> point_of_marker(bodies_.size());
  for (size_t b = 0; b < bodies_.size(); ++b) point_of_marker[b].assign(bodies_[b].markers.size(), -1);
  if (rows.empty() || columns.empty()) return point_of_marker;
  const double forbidden = std::numeric_limits<double>::max();
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(rows.size(), std::max(rows.size(), columns.size()), forbidden);
  for (size_t r = 0; r < rows.size(); ++r)
    for (size_t c = 0; c < columns.size(); ++c) {
      const double d = (points[columns[c]] - places[r]).norm();
      if (d <= options_.gate_m) cost(r, c) = d;
    }
  const std::vector<int> chosen = SolveAssignment(cost, forbidden);
  for (size_t r = 0; r < rows.size(); ++r)
    if (chosen[r] >= 0 && chosen[r] < static_cast<int>(columns.size()))
      point_of_marker[rows[r].first][rows[r].second] = columns[chosen[r]];
  return point_of_marker;
}

BodyPose RigidBodyTracker::Fit(int body, const Rigid3d& predicted, std::vector<int> point_of_marker,
                               const std::vector<Eigen::Vector3d>& points) const {
  const RigidBodyDefinition& def = bodies_[body];
  const int n = static_cast<int>(def.markers.size());
  BodyPose pose;
  while (true) {
    const int seen = Seen(point_of_marker);
    if (seen < 2) {
      pose.reason = std::to_string(seen) + " of its markers near where they were going";
      return pose;
    }
    std::vector<Eigen::Vector3d> from, to;
    std::vector<double> weights;
    for (int m = 0; m < n; ++m) {
      from.push_back(def.markers[m]);
      const bool measured = point_of_marker[m] >= 0;
      to.push_back(measured ? points[point_of_marker[m]] : predicted * def.markers[m]);
      weights.push_back(measured ? 1.0 : kPredictionWeight);
    }
    const Rigid3d fit = FitRigid(from, to, weights);
    int worst = -1;
    double worst_error = 0, sum = 0;
    for (int m = 0; m < n; ++m) {
      if (point_of_marker[m] < 0) continue;
      const double e = (fit * def.markers[m] - points[point_of_marker[m]]).norm();
      sum += e * e;
      if (e > worst_error) worst_error = e, worst = m;
    }
    if (worst_error > options_.match_tolerance_m) {
      if (seen > 3) {
        point_of_marker[worst] = -1;
        continue;
      }
      pose.reason = "its " + std::to_string(seen) + " points do not fit its layout (one " + Mm(worst_error) + " off)";
      return pose;
    }
    pose.state = seen >= 3 ? BodyState::kTracked : BodyState::kPredicted;
    pose.world_from_body = fit;
    pose.pivot = fit * def.pivot;
    pose.residual_mm = 1000 * std::sqrt(sum / seen);
    pose.markers_seen = seen;
    pose.point_of_marker = std::move(point_of_marker);
    return pose;
  }
}

void RigidBodyTracker::Acquire(const std::vector<int>& group, int64_t frame_id,
                               const std::vector<Eigen::Vector3d>& points, std::vector<BodyPose>* poses) {
  std::vector<int> lost;
  for (int b : group)
    if ((*poses)[b].state == BodyState::kLost) lost.push_back(b);
  if (lost.empty()) return;
  const RigidBodyDefinition& def = bodies_[lost.front()];
  const int n = static_cast<int>(def.markers.size());
  const std::vector<BodyMatch> readings = FindBody(def, points, taken_, std::min(options_.markers_to_acquire, n), options_);
  // The readings on points of their own, best first; one that another reading of its points
  // (as many markers) contradicts is not taken.
  std::vector<BodyMatch> found;
  int contradicted = 0;
  for (size_t i = 0; i < readings.size(); ++i) {
    if (std::any_of(found.begin(), found.end(), [&](const BodyMatch& f) { return ShareAPoint(f, readings[i]); }))
      continue;
    const bool rival = std::any_of(readings.begin(), readings.end(), [&](const BodyMatch& r) {
      return &r != &readings[i] && r.seen == readings[i].seen && ShareAPoint(r, readings[i]);
    });
    if (rival) {
      ++contradicted;
      continue;
    }
    found.push_back(readings[i]);
  }
  auto refuse = [&](const std::string& why) {
    for (int b : lost) {
      (*poses)[b].state = BodyState::kAmbiguous;
      (*poses)[b].reason = why;
    }
  };
  if (found.empty()) {
    if (contradicted > 0)
      refuse("its markers fit the same points in more than one order (a part of its layout in sight is symmetric)");
    else
      for (int b : lost)
        if ((*poses)[b].reason.empty()) (*poses)[b].reason = "not found among the points";
    return;
  }
  std::vector<int> pairing(lost.size(), -1);
  if (lost.size() == 1 && found.size() == 1) {
    pairing[0] = 0;
  } else {
    // Told apart by where each body was last seen.
    const int remember = static_cast<int>(std::lround(options_.remember_s * options_.fps));
    Eigen::MatrixXd cost(lost.size(), found.size());
    for (size_t i = 0; i < lost.size(); ++i) {
      const History& h = history_[lost[i]];
      const std::optional<Eigen::Vector3d> last =
          h.empty() ? bodies_[lost[i]].start_position : std::optional<Eigen::Vector3d>(h.back().pose.translation);
      if (!last || (!h.empty() && frame_id - h.back().frame > remember)) {
        std::string names;
        for (int b : group) names += (names.empty() ? "'" : ", '") + bodies_[b].name + "'";
        refuse(std::to_string(found.size()) + " found; " +
               (group.size() > 1 ? "bodies " + names + " share one layout" : "found in more than one place") +
               " and '" + bodies_[lost[i]].name + "' was not seen in the last " + Seconds(options_.remember_s) +
               (h.empty() ? " (nor given a start position)" : "") + " to tell which is which");
        return;
      }
      for (size_t j = 0; j < found.size(); ++j)
        cost(i, j) = (found[j].world_from_body.translation - *last).norm();
    }
    double best = std::numeric_limits<double>::infinity(), second = best;
    std::vector<int> trial(lost.size(), -1);
    std::vector<bool> used(found.size(), false);
    const int pairs = static_cast<int>(std::min(lost.size(), found.size()));
    ForEachPairing(cost, 0, &trial, &used, pairs, 0.0, [&](const std::vector<int>& p, double sum) {
      if (sum < best) {
        second = best, best = sum;
        pairing = p;
      } else if (sum < second) {
        second = sum;
      }
    });
    if (second - best < options_.continuity_margin_m) {
      refuse("not told apart by where they were: the nearest pairing (" + Mm(best) + " from their last places) beats the next by " +
             Mm(second - best) + ", " + Mm(options_.continuity_margin_m) + " needed");
      return;
    }
  }
  for (size_t i = 0; i < lost.size(); ++i) {
    if (pairing[i] < 0) continue;
    const BodyMatch& m = found[pairing[i]];
    BodyPose& pose = (*poses)[lost[i]];
    pose = Fit(lost[i], m.world_from_body, m.point_of_marker, points);
    if (pose.state != BodyState::kLost) Take(pose);
  }
}

void RigidBodyTracker::Take(const BodyPose& pose) {
  for (int p : pose.point_of_marker)
    if (p >= 0) taken_[p] = true;
}

void RigidBodyTracker::Remember(int body, int64_t frame_id, const BodyPose& pose) {
  if (pose.state != BodyState::kTracked) return;
  History& h = history_[body];
  h.push_back({frame_id, pose.world_from_body});
  while (h.size() > 1 && h.back().frame - h.front().frame > kVelocityFrames) h.pop_front();
}

std::vector<BodyPose> RigidBodyTracker::Track(int64_t frame_id, const std::vector<Eigen::Vector3d>& points) {
  taken_.assign(points.size(), false);
  std::vector<BodyPose> poses(bodies_.size());
  std::vector<std::optional<Rigid3d>> predicted(bodies_.size());
  for (size_t b = 0; b < bodies_.size(); ++b) predicted[b] = Predict(static_cast<int>(b), frame_id);
  const std::vector<std::vector<int>> associated = Associate(predicted, points);
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (!predicted[b]) continue;
    poses[b] = Fit(static_cast<int>(b), *predicted[b], associated[b], points);
    if (poses[b].state != BodyState::kLost) Take(poses[b]);
  }
  for (const std::vector<int>& group : layout_groups_) Acquire(group, frame_id, points, &poses);
  for (size_t b = 0; b < bodies_.size(); ++b) Remember(static_cast<int>(b), frame_id, poses[b]);
  return poses;
}

}  // namespace mocap::recon

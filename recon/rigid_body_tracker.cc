#include "recon/rigid_body_tracker.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <set>
#include <utility>

#include "core/error.h"
#include "core/number_text.h"
#include "recon/assignment.h"

namespace mocap::recon {
namespace {

// The prediction's markers, weighed in beside the seen ones: enough to set the turn about the
// line through two seen markers (or three nearly on a line), too little to move them.
constexpr double kPredictionWeight = 1e-3;
// The prediction weighed in as two seen markers' images are refined on: its markers' places at
// this many ideal pixels per metre off (5 mm counts as 0.1 px, the images' noise), so that it
// sets what the images leave loose (the turn about the markers' line) and moves little else.
constexpr double kPriorPxPerM = 20;
// A body missed for this long is still predicted (its markers hidden a moment), not looked for
// again from scratch.
constexpr double kCoastS = 0.05;
// The span of frames a body's velocity is measured over: four frames at 262 fps average the
// poses' noise fourfold and lag a 10 m/s^2 swing by 0.3 mm.
constexpr int64_t kVelocityFrames = 4;

std::string Seconds(double s) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f s", s);
  return text;
}

// The point each marker took, by index (-1: none).
std::vector<std::optional<Eigen::Vector3d>> PointsOf(const std::vector<int>& point_of_marker,
                                                     const std::vector<Eigen::Vector3d>& points) {
  std::vector<std::optional<Eigen::Vector3d>> at(point_of_marker.size());
  for (size_t m = 0; m < point_of_marker.size(); ++m)
    if (point_of_marker[m] >= 0) at[m] = points[point_of_marker[m]];
  return at;
}

bool ShareAPoint(const BodyMatch& a, const BodyMatch& b) {
  for (int p : a.point_of_marker)
    if (p >= 0 &&
        std::find(b.point_of_marker.begin(), b.point_of_marker.end(), p) != b.point_of_marker.end())
      return true;
  return false;
}

// Every injective pairing of `bodies` with readings (as many pairs as the fewer of them), with
// its summed cost; calls `visit(pairing, cost)` with pairing[i] the reading of bodies[i] or -1.
template <class Visit>
void ForEachPairing(const Eigen::MatrixXd& cost, int row, std::vector<int>* pairing,
                    std::vector<bool>* used, int pairs_left, double sum, const Visit& visit) {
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
  if (rows - row - 1 >= pairs_left)
    ForEachPairing(cost, row + 1, pairing, used, pairs_left, sum, visit);
}

}  // namespace

const char* BodyStateName(BodyState state) {
  switch (state) {
    case BodyState::kTracked:
      return "tracked";
    case BodyState::kPredicted:
      return "predicted";
    case BodyState::kLost:
      return "lost";
    case BodyState::kAmbiguous:
      return "ambiguous";
  }
  return "?";
}

RigidBodyTracker::RigidBodyTracker(std::vector<RigidBodyDefinition> bodies,
                                   RigidBodyOptions options)
    : bodies_(std::move(bodies)), options_(options), history_(bodies_.size()) {
  std::set<std::string> names;
  for (const RigidBodyDefinition& body : bodies_) {
    ValidateRigidBody(body, options_);
    if (!names.insert(body.name).second)
      throw InputError("two rigid bodies are named '" + body.name + "'");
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
  if (h.empty() ||
      frame_id - h.back().frame > std::max<int64_t>(1, std::lround(kCoastS * options_.fps)))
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
  predicted.rotation =
      Eigen::Quaterniond(Eigen::AngleAxisd(turn.angle() * ahead / span, turn.axis())) *
      last.pose.rotation;
  predicted.translation =
      last.pose.translation + (last.pose.translation - from->pose.translation) * (ahead / span);
  return predicted;
}

std::vector<std::vector<int>> RigidBodyTracker::Associate(
    const std::vector<std::optional<Rigid3d>>& predicted,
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
  for (size_t b = 0; b < bodies_.size(); ++b)
    point_of_marker[b].assign(bodies_[b].markers.size(), -1);
  if (rows.empty() || columns.empty()) return point_of_marker;
  const double forbidden = std::numeric_limits<double>::max();
  Eigen::MatrixXd cost =
      Eigen::MatrixXd::Constant(rows.size(), std::max(rows.size(), columns.size()), forbidden);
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

BodyPose RigidBodyTracker::Fit(int body, const Rigid3d& predicted,
                               std::vector<std::optional<Eigen::Vector3d>> seen_at,
                               std::vector<int> point_of_marker) const {
  const RigidBodyDefinition& def = bodies_[body];
  const int n = static_cast<int>(def.markers.size());
  BodyPose pose;
  while (true) {
    const int seen = static_cast<int>(
        std::count_if(seen_at.begin(), seen_at.end(), [](const auto& p) { return p.has_value(); }));
    if (seen < 2) {
      pose.reason = std::to_string(seen) + " of its markers near where they were going";
      return pose;
    }
    std::vector<Eigen::Vector3d> from, to;
    std::vector<double> weights;
    for (int m = 0; m < n; ++m) {
      from.push_back(def.markers[m]);
      to.push_back(seen_at[m].value_or(predicted * def.markers[m]));
      weights.push_back(seen_at[m] ? 1.0 : kPredictionWeight);
    }
    const Rigid3d fit = FitRigid(from, to, weights);
    int worst = -1;
    double worst_error = 0, sum = 0;
    for (int m = 0; m < n; ++m) {
      if (!seen_at[m]) continue;
      const double e = (fit * def.markers[m] - *seen_at[m]).norm();
      sum += e * e;
      if (e > worst_error) worst_error = e, worst = m;
    }
    if (worst_error > options_.match_tolerance_m) {
      if (seen > 3) {
        seen_at[worst].reset();
        point_of_marker[worst] = -1;
        continue;
      }
      pose.reason = "its " + std::to_string(seen) + " points do not fit its layout (one " +
                    MillimetresText(worst_error) + " off)";
      return pose;
    }
    pose.state = seen >= 3 ? BodyState::kTracked : BodyState::kPredicted;
    pose.world_from_body = fit;
    pose.pivot = fit * def.pivot;
    pose.residual_mm = 1000 * std::sqrt(sum / seen);
    pose.markers_seen = seen;
    pose.point_of_marker = std::move(point_of_marker);
    pose.marker_points = std::move(seen_at);
    return pose;
  }
}

std::optional<Point3D> RigidBodyTracker::MeasureFromImages(PreparedFrame* images,
                                                           const Eigen::Vector3d& predicted) const {
  std::vector<RayView> views, whole;
  for (int c = 0; c < images->num_cameras(); ++c) {
    const std::optional<Eigen::Vector2d> at = images->ProjectIdeal(c, predicted);
    if (!at) continue;
    const int p = images->Nearest(c, *at, options_.gate_px);
    if (p < 0) continue;
    views.push_back({c, p});
    if (images->roundness(c, p) >= options_.min_roundness && !images->split_half(c, p))
      whole.push_back({c, p});
  }
  // Whole images where two or more see it: a partly hidden one's centre is off towards the part
  // in sight.
  if (whole.size() >= 2) views = whole;
  if (views.size() < 2) return std::nullopt;
  std::optional<Point3D> point = TriangulateViews(*images, views);
  while (point && views.size() > 2) {
    size_t worst = 0;
    double worst_px = 0;
    for (size_t v = 0; v < views.size(); ++v) {
      const std::optional<Eigen::Vector2d> at =
          images->ProjectIdeal(views[v].camera, point->position);
      const double px = at ? (*at - images->ideal(views[v].camera, views[v].point)).norm() : 1e9;
      if (px > worst_px) worst_px = px, worst = v;
    }
    if (worst_px <= options_.view_outlier_px) break;
    views.erase(views.begin() + static_cast<std::ptrdiff_t>(worst));
    point = TriangulateViews(*images, views);
  }
  if (!point || point->residual_px > options_.max_residual_px ||
      (point->position - predicted).norm() > options_.gate_m)
    return std::nullopt;
  for (const RayView& v : views) images->set_used(v.camera, v.point);
  point->views = views;
  return point;
}

void RigidBodyTracker::RefineOnImages(int body, const std::vector<std::vector<RayView>>& views,
                                      const PreparedFrame& images,
                                      const std::optional<Rigid3d>& predicted,
                                      BodyPose* pose) const {
  const RigidBodyDefinition& def = bodies_[body];
  std::vector<std::pair<int, RayView>> observations;  // (marker, view) of the markers fitted
  for (size_t m = 0; m < def.markers.size(); ++m)
    if (pose->marker_points[m])
      for (const RayView& v : views[m]) observations.emplace_back(static_cast<int>(m), v);
  if (observations.size() < (predicted ? 4u : 6u)) return;
  const int n = static_cast<int>(def.markers.size());
  const int prior_rows = predicted ? 3 * n : 0;
  const Rigid3d start = pose->world_from_body;
  // The reprojection errors (ideal px) at the pose turned by `turn` (a rotation vector, world)
  // and shifted by `shift`.
  auto residuals = [&](const Eigen::Matrix<double, 6, 1>& x, Eigen::VectorXd* r) {
    const Eigen::Vector3d turn = x.head<3>();
    const Eigen::Matrix3d rotation =
        (turn.norm() > 0 ? Eigen::AngleAxisd(turn.norm(), turn.normalized()).toRotationMatrix()
                         : Eigen::Matrix3d::Identity()) *
        start.rotation.toRotationMatrix();
    r->resize(2 * observations.size() + prior_rows);
    for (size_t i = 0; i < observations.size(); ++i) {
      const auto& [m, v] = observations[i];
      const Eigen::Vector3d world = rotation * def.markers[m] + start.translation + x.tail<3>();
      const std::optional<Eigen::Vector2d> at = images.ProjectIdeal(v.camera, world);
      if (!at) return false;
      r->segment<2>(2 * i) = *at - images.ideal(v.camera, v.point);
    }
    for (int m = 0; m < n && predicted; ++m) {
      const Eigen::Vector3d world = rotation * def.markers[m] + start.translation + x.tail<3>();
      r->segment<3>(2 * observations.size() + 3 * m) =
          kPriorPxPerM * (world - *predicted * def.markers[m]);
    }
    return true;
  };
  Eigen::Matrix<double, 6, 1> x = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::VectorXd r, r_step;
  if (!residuals(x, &r)) return;
  const double start_cost = r.squaredNorm();
  double cost = start_cost;
  std::vector<Eigen::VectorXd> columns(6);  // the Jacobian's, by forward differences
  for (int iteration = 0; iteration < 5; ++iteration) {
    constexpr double kStep = 1e-7;  // rad and m: well inside the pose's precision
    for (int k = 0; k < 6; ++k) {
      Eigen::Matrix<double, 6, 1> probe = x;
      probe[k] += kStep;
      if (!residuals(probe, &r_step)) return;
      columns[k] = (r_step - r) / kStep;
    }
    Eigen::Matrix<double, 6, 6> normal;
    Eigen::Matrix<double, 6, 1> gradient;
    for (int a = 0; a < 6; ++a) {
      gradient[a] = columns[a].dot(r);
      for (int b = 0; b < 6; ++b) normal(a, b) = columns[a].dot(columns[b]);
    }
    const Eigen::Matrix<double, 6, 1> step = normal.ldlt().solve(-gradient);
    if (!step.allFinite() || !residuals(x + step, &r_step) || r_step.squaredNorm() >= cost) break;
    x += step;
    r = r_step;
    cost = r.squaredNorm();
    if (step.norm() < 1e-9) break;
  }
  if (!(cost < start_cost)) return;
  const Eigen::Vector3d turn = x.head<3>();
  Rigid3d refined;
  refined.rotation =
      Eigen::Quaterniond(turn.norm() > 0
                             ? Eigen::AngleAxisd(turn.norm(), turn.normalized()) * start.rotation
                             : start.rotation)
          .normalized();
  refined.translation = start.translation + x.tail<3>();
  pose->world_from_body = refined;
  pose->pivot = refined * def.pivot;
  double sum = 0;
  for (size_t m = 0; m < def.markers.size(); ++m)
    if (pose->marker_points[m])
      sum += (refined * def.markers[m] - *pose->marker_points[m]).squaredNorm();
  pose->residual_mm = 1000 * std::sqrt(sum / pose->markers_seen);
}

namespace {

// The readings on points of their own, best first; one that another reading of its points (as
// many markers) contradicts is not taken, and counted in `contradicted`.
std::vector<BodyMatch> ReadingsOfTheirOwn(const std::vector<BodyMatch>& readings,
                                          int* contradicted) {
  std::vector<BodyMatch> found;
  for (size_t i = 0; i < readings.size(); ++i) {
    if (std::any_of(found.begin(), found.end(),
                    [&](const BodyMatch& f) { return ShareAPoint(f, readings[i]); }))
      continue;
    const bool rival = std::any_of(readings.begin(), readings.end(), [&](const BodyMatch& r) {
      return &r != &readings[i] && r.seen == readings[i].seen && ShareAPoint(r, readings[i]);
    });
    if (rival) {
      ++*contradicted;
      continue;
    }
    found.push_back(readings[i]);
  }
  return found;
}

}  // namespace

std::string RigidBodyTracker::PairByContinuity(const std::vector<int>& group,
                                               const std::vector<int>& lost,
                                               const std::vector<BodyMatch>& found,
                                               int64_t frame_id, std::vector<int>* pairing) const {
  pairing->assign(lost.size(), -1);
  if (lost.size() == 1 && found.size() == 1) {
    (*pairing)[0] = 0;
    return "";
  }
  const int remember = static_cast<int>(std::lround(options_.remember_s * options_.fps));
  Eigen::MatrixXd cost(lost.size(), found.size());
  for (size_t i = 0; i < lost.size(); ++i) {
    const History& h = history_[lost[i]];
    const std::optional<Eigen::Vector3d> last =
        h.empty() ? bodies_[lost[i]].start_position
                  : std::optional<Eigen::Vector3d>(h.back().pose.translation);
    if (!last || (!h.empty() && frame_id - h.back().frame > remember)) {
      std::string names;
      for (int b : group) names += (names.empty() ? "'" : ", '") + bodies_[b].name + "'";
      return (group.size() > 1
                  ? "bodies " + names + " share one layout (" + std::to_string(found.size()) +
                        " found)"
                  : std::string("found in ") + std::to_string(found.size()) + " places") +
             ", told apart only by where each was last seen (within " +
             Seconds(options_.remember_s) + ") or its start_position, and '" +
             bodies_[lost[i]].name + "' has " +
             (h.empty()
                  ? "neither"
                  : "not been seen for " + Seconds((frame_id - h.back().frame) / options_.fps));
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
      *pairing = p;
    } else if (sum < second) {
      second = sum;
    }
  });
  if (second - best >= options_.continuity_margin_m) return "";
  pairing->assign(lost.size(), -1);
  return "not told apart by where they were: the nearest pairing (" + MillimetresText(best) +
         " from their last places) beats the next by " + MillimetresText(second - best) + ", " +
         MillimetresText(options_.continuity_margin_m) + " needed";
}

void RigidBodyTracker::Acquire(const std::vector<int>& group, int64_t frame_id,
                               const std::vector<Eigen::Vector3d>& points,
                               std::vector<BodyPose>* poses, const Found* found_in) {
  std::vector<int> lost;
  for (int b : group)
    if ((*poses)[b].state == BodyState::kLost) lost.push_back(b);
  if (lost.empty()) return;
  const RigidBodyDefinition& def = bodies_[lost.front()];
  const int n = static_cast<int>(def.markers.size());
  std::vector<BodyMatch> readings =
      FindBody(def, points, taken_, std::min(options_.markers_to_acquire, n), options_);
  // Three markers leave a body no check on its points: the fit turns to meet a point where two
  // rays of other images merely cross near the layout's place (a drone's marker 10 mm off, the
  // body 7 deg turned). Found from three, each must be seen by three cameras or more.
  if (found_in != nullptr) {
    readings.erase(std::remove_if(readings.begin(), readings.end(),
                                  [&](const BodyMatch& r) {
                                    if (r.seen > 3) return false;
                                    for (int p : r.point_of_marker)
                                      if (p >= 0 && (*found_in->views)[p].size() < 3) return true;
                                    return false;
                                  }),
                   readings.end());
  }
  int contradicted = 0;
  const std::vector<BodyMatch> found = ReadingsOfTheirOwn(readings, &contradicted);
  auto refuse = [&](const std::string& why) {
    for (int b : lost) {
      (*poses)[b].state = BodyState::kAmbiguous;
      (*poses)[b].reason = why;
    }
  };
  if (found.empty()) {
    if (contradicted > 0) {
      refuse(
          "its markers fit the same points in more than one order (a part of its layout in sight "
          "is symmetric)");
    } else {
      for (int b : lost)
        if ((*poses)[b].reason.empty()) (*poses)[b].reason = "not found among the points";
    }
    return;
  }
  std::vector<int> pairing;
  const std::string refusal = PairByContinuity(group, lost, found, frame_id, &pairing);
  if (!refusal.empty()) {
    refuse(refusal);
    return;
  }
  for (size_t i = 0; i < lost.size(); ++i) {
    if (pairing[i] < 0) continue;
    const BodyMatch& m = found[pairing[i]];
    BodyPose& pose = (*poses)[lost[i]];
    pose = Fit(lost[i], m.world_from_body, PointsOf(m.point_of_marker, points), m.point_of_marker);
    if (pose.state == BodyState::kTracked && found_in != nullptr) {
      std::vector<std::vector<RayView>> views(m.point_of_marker.size());
      for (size_t k = 0; k < views.size(); ++k)
        if (m.point_of_marker[k] >= 0) views[k] = (*found_in->views)[m.point_of_marker[k]];
      RefineOnImages(lost[i], views, *found_in->images, std::nullopt, &pose);
    }
    if (pose.state != BodyState::kLost) Take(lost[i], pose, points);
  }
}

void RigidBodyTracker::Take(int body, const BodyPose& pose,
                            const std::vector<Eigen::Vector3d>& points) {
  for (int p : pose.point_of_marker)
    if (p >= 0) taken_[p] = true;
  // A marker measured from its images has its point among `points` too, where three cameras saw it.
  const double radius = bodies_[body].diameter_m / 2;
  for (const std::optional<Eigen::Vector3d>& at : pose.marker_points) {
    if (!at) continue;
    for (size_t p = 0; p < points.size(); ++p)
      if ((points[p] - *at).norm() < radius) taken_[p] = true;
  }
}

void RigidBodyTracker::Remember(int body, int64_t frame_id, const BodyPose& pose) {
  if (pose.state != BodyState::kTracked) return;
  History& h = history_[body];
  h.push_back({frame_id, pose.world_from_body});
  while (h.size() > 1 && h.back().frame - h.front().frame > kVelocityFrames) h.pop_front();
}

std::vector<BodyPose> RigidBodyTracker::Track(int64_t frame_id,
                                              const std::vector<Eigen::Vector3d>& points,
                                              PreparedFrame* images) {
  taken_.assign(points.size(), false);
  std::vector<BodyPose> poses(bodies_.size());
  std::vector<std::optional<Rigid3d>> predicted(bodies_.size());
  for (size_t b = 0; b < bodies_.size(); ++b) predicted[b] = Predict(static_cast<int>(b), frame_id);
  const std::vector<std::vector<int>> associated =
      images != nullptr ? std::vector<std::vector<int>>() : Associate(predicted, points);
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (!predicted[b]) continue;
    const int n = static_cast<int>(bodies_[b].markers.size());
    if (images != nullptr) {
      std::vector<std::optional<Eigen::Vector3d>> seen_at(n);
      std::vector<std::vector<RayView>> views(n);
      for (int m = 0; m < n; ++m) {
        if (const std::optional<Point3D> p =
                MeasureFromImages(images, *predicted[b] * bodies_[b].markers[m])) {
          seen_at[m] = p->position;
          views[m] = p->views;
        }
      }
      poses[b] =
          Fit(static_cast<int>(b), *predicted[b], std::move(seen_at), std::vector<int>(n, -1));
      // The prediction only where the images leave the pose loose: two markers seen. (Weighed in
      // always, as strongly as an image, it lags a body that speeds up and feeds its lag back: a
      // carried box 10 mm off.)
      if (poses[b].state != BodyState::kLost)
        RefineOnImages(static_cast<int>(b), views, *images,
                       poses[b].state == BodyState::kPredicted ? predicted[b] : std::nullopt,
                       &poses[b]);
    } else {
      poses[b] =
          Fit(static_cast<int>(b), *predicted[b], PointsOf(associated[b], points), associated[b]);
    }
    if (poses[b].state != BodyState::kLost) Take(static_cast<int>(b), poses[b], points);
  }
  const bool any_lost = std::any_of(poses.begin(), poses.end(),
                                    [](const BodyPose& p) { return p.state == BodyState::kLost; });
  if (images != nullptr && any_lost) {
    // Lost bodies are looked for among the points of the images no marker took, two cameras
    // enough, as a body is counted in sight.
    CorrespondenceOptions two_views;
    two_views.min_cameras = 2;
    std::vector<Eigen::Vector3d> candidates;
    std::vector<std::vector<RayView>> candidate_views;
    for (const Point3D& p : FindPoints(images, two_views)) {
      candidates.push_back(p.position);
      candidate_views.push_back(p.views);
    }
    taken_.assign(candidates.size(), false);
    const Found found{images, &candidate_views};
    for (const std::vector<int>& group : layout_groups_)
      Acquire(group, frame_id, candidates, &poses, &found);
  } else {
    for (const std::vector<int>& group : layout_groups_) Acquire(group, frame_id, points, &poses);
  }
  for (size_t b = 0; b < bodies_.size(); ++b) Remember(static_cast<int>(b), frame_id, poses[b]);
  return poses;
}

std::vector<BodyPose> TrackBesideSubject(RigidBodyTracker* bodies, const Rig& rig,
                                         const ObservationFrame& blobs,
                                         const TrackedFrame& subject) {
  PreparedFrame images(rig, blobs);
  for (const TrackedMarker& m : subject.markers)
    for (const RayView& v : m.views) images.set_used(v.camera, v.point);
  return TrackBesideSubject(bodies, std::move(images), subject);
}

std::vector<BodyPose> TrackBesideSubject(RigidBodyTracker* bodies, PreparedFrame images,
                                         const TrackedFrame& subject) {
  std::vector<Eigen::Vector3d> points;
  for (const Point3D& p : subject.unlabeled) points.push_back(p.position);
  return bodies->Track(subject.frame_id, points, &images);
}

}  // namespace mocap::recon

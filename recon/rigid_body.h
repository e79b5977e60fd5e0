#pragma once
// Rigid bodies: three or more markers fixed to one object (a prop, a tool, a drone), whose
// layout is known. A body is found among a frame's unlabeled points by its distance signature
// (every pair of its markers keeps its distance), placed in 6 DOF by a proper rigid fit, and
// refused where its layout cannot tell its markers apart (a layout that fits itself with markers
// exchanged: its mirror, or a turn of it, reads the same).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "core/rigid3.h"

namespace mocap::recon {

struct RigidBodyDefinition {
  std::string name;
  std::vector<Eigen::Vector3d> markers;             // in the body's frame (m)
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();  // the point whose pose is reported, body frame
  double diameter_m = 0.014;                        // the markers' diameter
  // Where the body is when a take starts (its body origin, world): what tells bodies of one
  // layout apart before either has been seen. Not needed for a layout of its own.
  std::optional<Eigen::Vector3d> start_position;
};

struct RigidBodyOptions {
  // A measured distance between two of a body's markers agrees with its layout within this, and
  // a fitted marker lies this close to its point (the markers' 3D error is 0.1-0.3 mm).
  double match_tolerance_m = 0.002;
  // A layout is refused when exchanging markers moves none of them further than this from
  // another's place: two readings of the same points would fit within the tolerance.
  double min_distinct_m = 0.004;
  // A tracked body's marker takes a point within this of its predicted place.
  double gate_m = 0.008;
  // ... or, measured from the images, an image within this of its predicted image (ideal px),
  // whole at this roundness (recon::RoundnessAgainstWhole), the worst of three or more views
  // dropped while off by more than view_outlier_px, and its views agreeing this well.
  double gate_px = 4.0;
  double min_roundness = 0.95;
  double view_outlier_px = 0.3;
  double max_residual_px = 1.5;
  // A body lost for longer than this is no longer told from an identical one by where it was.
  double remember_s = 1.0;
  // Two identical bodies found again are told apart by where each was last when the nearer
  // pairing beats the other by this much (summed over the bodies).
  double continuity_margin_m = 0.05;
  // A lost body is found again from this many of its markers. A triangle can be matched by
  // chance among other points: a second reading anywhere among them makes the body wait for
  // continuity (RigidBodyTracker) rather than take either.
  int markers_to_acquire = 3;
  double fps = 262;
};

// Throws an InputError naming the body when it cannot be tracked: fewer than three markers,
// two closer than a marker's diameter (their images merge), markers on one line (its turn about
// the line is not seen), or a layout that fits itself with markers exchanged.
void ValidateRigidBody(const RigidBodyDefinition& body, const RigidBodyOptions& options);

// Two definitions with the same layout (the same distances in some order of their markers):
// such bodies are told apart only by continuity.
bool SameLayout(const RigidBodyDefinition& a, const RigidBodyDefinition& b,
                const RigidBodyOptions& options);

// The proper rigid transform (a rotation, no reflection) taking `from` onto `to` in weighted
// least squares. Eigen::umeyama has no weights; two seen markers and a prediction need them.
Rigid3d FitRigid(const std::vector<Eigen::Vector3d>& from, const std::vector<Eigen::Vector3d>& to,
                 const std::vector<double>& weights);

// One reading of a body among points: which point each of its markers took.
struct BodyMatch {
  std::vector<int> point_of_marker;  // -1: the marker is not among the points
  Rigid3d world_from_body;
  double rms_m = 0;  // the fitted markers' distance from their points
  double max_m = 0;
  int seen = 0;  // markers that took a point
};

// Every reading of `body` among the points not `taken` that places `min_markers` or more of its
// markers, each pair's distance agreeing with the layout and every marker fitting its point
// within the match tolerance after a proper rigid fit; only readings no other extends (a
// reading that leaves out a marker another reading places on the same points is dropped).
// Best first: more markers, then a smaller RMS.
std::vector<BodyMatch> FindBody(const RigidBodyDefinition& body,
                                const std::vector<Eigen::Vector3d>& points,
                                const std::vector<bool>& taken, int min_markers,
                                const RigidBodyOptions& options);

// A body's layout measured from frames of its markers (world, a hidden marker nullopt): every
// frame that shows them all fitted onto the first such frame (a proper rigid fit) and averaged,
// three times over. The body's frame: its origin at the markers' centroid, its axes the world's
// at the first such frame; the pivot there, or at `pivot_world` (where the pivot was then).
struct MeasuredBody {
  RigidBodyDefinition body;
  int frames = 0;        // frames that showed every marker
  double spread_mm = 0;  // RMS of the markers' distance from the layout over those frames:
                         // how rigidly they held (a marker slipping, or a wrong label)
};
// InputError naming the body when no frame shows every marker; the layout is not validated.
MeasuredBody MeasureRigidBody(
    const std::string& name, const std::vector<std::vector<std::optional<Eigen::Vector3d>>>& frames,
    const std::optional<Eigen::Vector3d>& pivot_world, double diameter_m);

// The body's markers in the world at `world_from_body`.
std::vector<Eigen::Vector3d> PlaceMarkers(const RigidBodyDefinition& body,
                                          const Rigid3d& world_from_body);

}  // namespace mocap::recon

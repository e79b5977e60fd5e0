#pragma once
// Labeled markers -> the figure's pose, frame by frame.
//
// Closed form (the paper's method, the live rig's default): no iteration over the figure.
//  1. Pelvis: position and attitude from its markers (weighted Kabsch).
//  2. Chest, then head: their markers plus the joint centre their parent puts them on.
//  3. Each limb (a ball joint, a hinge, then a hinge or two at the end: shoulder-elbow-wrist,
//     hip-knee-ankle), outward: the middle segment's attitude from every point whose place in
//     its frame is known (its own markers; the marker on the hinge axis above it; the proximal
//     joint centre and the end's markers at the previous frame's angles, weighted low); then the
//     upper segment from the proximal joint centre, the hinge's centre and axis and its own
//     marker; the hinge angle is what turns one into the other; then the end's angles from its
//     markers about its hinge axes.
//  Marker weights come with the frame: a filled marker counts less (IkOptions::filled_weight
//  is what callers usually give it), a missing one (weight 0) not at all. A joint whose markers
//  are all missing keeps its previous angle, so the figure stays whole.
// Refinement (optional, OpenSim's formulation): weighted least squares of every marker's
// distance to where the figure puts it, over all 34 DOF within the joint limits, by
// Gauss-Newton started from the closed form.

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "core/option_table.h"
#include "ik/figure.h"

namespace mocap::ik {

// One frame of labeled markers (marker-set order).
struct MarkerFrame {
  std::vector<Eigen::Vector3d> position;  // world, m
  std::vector<double> weight;             // 0: missing; 1: measured; between: less sure
};

struct IkOptions {
  double filled_weight = 0.3;            // what callers give a filled marker (see MarkerWeight)
  double prior_weight = 0.2;             // of points placed with the previous frame's angles
  bool refine = false;                   // run the least-squares refinement after the closed form
  bool refine_only_when_needed = false;  // ... only on frames with a marker missing or filled,
                                         // or where the closed form misses a marker by more
  double refine_residual_m = 0.005;      // ... than this
  int max_iterations = 6;                // of the refinement
  double step_tolerance = 1e-7;  // refinement stops when the largest step is smaller (rad or m)
  std::string Validate() const;  // empty when valid, else what is wrong
};

// The keys of a scenario's `ik` block that set the solve (scenarios/README.md).
const OptionTable<IkOptions>& IkOptionKeys();

// A pull of each segment's rotation (parent_from_segment) toward a target's: a prior from
// outside the frame (where the markers seen leave a joint loose, its rotation bridged from the
// frames around). weight[s] per square radian of the segment's DOF, in the markers' weights per
// square metre (noise^2 / sigma^2 for a prior of sigma radians); 0: none. The root is not pulled.
struct RotationPrior {
  Pose target;
  std::vector<double> weight;  // (segments)
};

struct IkResult {
  Pose pose;
  PoseInWorld placed;       // joint centres and the figure's markers for `pose`
  double marker_rms_m = 0;  // over markers with weight > 0: where the figure puts them vs
  double marker_max_m = 0;  // where they were measured
  int held_joints = 0;      // joints that kept the previous angle (no markers)
  int iterations = 0;       // of the refinement (0: closed form only)
};

class FigureSolver {
 public:
  // Throws InputError naming the joint and the segment when the figure's markers cannot
  // determine a joint (e.g. no marker on a hand: the wrist). A branch of the figure with no
  // marker anywhere on it (the arms, chest and head of a lower-body marker set) is not worn:
  // it is not solved and holds the zero pose.
  FigureSolver(Figure figure, const IkOptions& options);
  // Solves one frame; the previous solution is the prior of the next (call Reset between
  // unrelated frames).
  IkResult Solve(const MarkerFrame& frame);
  // The closed form alone, with the current prior.
  Pose SolveClosedForm(const MarkerFrame& frame, int* held_joints = nullptr) const;
  // The refinement from `start`; returns the iterations run in `iterations`. With `prior`, its
  // pulls are weighed in beside the markers.
  Pose Refine(const Pose& start, const MarkerFrame& frame, int* iterations = nullptr,
              const RotationPrior* prior = nullptr) const;
  void Reset();
  const Figure& figure() const { return figure_; }
  // The segments no marker is on, nor on any segment below them (empty for a whole set).
  std::vector<std::string> UnwornSegments() const;

 private:
  struct Limb {  // upper (ball) -> middle (hinge) -> end (hinge or two hinges)
    int upper = -1, middle = -1, end = -1;
  };
  void SolveTrunkSegment(int segment, const MarkerFrame& frame, PoseInWorld* world, Pose* pose,
                         int* held) const;
  void SolveLimb(const Limb& limb, const MarkerFrame& frame, PoseInWorld* world, Pose* pose,
                 int* held) const;
  void ClampToLimits(int segment, Eigen::Quaterniond* rotation) const;

  Figure figure_;
  IkOptions options_;
  std::vector<std::vector<int>> markers_on_;  // per segment
  std::vector<uint8_t> worn_;                 // per segment: a marker on it or below it
  std::vector<int> trunk_;                    // pelvis, chest, head (segments solved by Kabsch)
  std::vector<Limb> limbs_;
  Pose prior_;
};

// Kabsch weight of a marker in a given state for callers mapping tracker output: measured 1,
// filled `options.filled_weight`, missing 0.
inline double MarkerWeight(bool measured, bool filled, const IkOptions& options) {
  return measured ? 1.0 : (filled ? options.filled_weight : 0.0);
}

// How far the figure, solved on `frame`'s markers at `pose`, may put each marker, per unit of
// a seen marker's noise (3D RMS, linearized: the pose's spread from the seen markers, weighed,
// carried to every marker). About 1 for a marker seen with its segment's others; large for a
// marker whose joints the markers seen leave loose (a foot with one marker left on the leg).
std::vector<double> PlacementSpread(const Figure& figure, const Pose& pose,
                                    const MarkerFrame& frame);

// The same spread of every marker, and of every segment's rotation (radians RMS over its DOF,
// per unit of noise: how loosely the markers seen hold the joint), with `prior` (may be null)
// weighed in as the refinement weighs it.
struct PoseSpread {
  std::vector<double> marker;    // (markers)
  std::vector<double> rotation;  // (segments); the root's: its attitude
};
PoseSpread SpreadOfPose(const Figure& figure, const Pose& pose, const MarkerFrame& frame,
                        const RotationPrior* prior = nullptr);

}  // namespace mocap::ik

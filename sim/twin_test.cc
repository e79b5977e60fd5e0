// The twin's line-of-sight truth: SightCone, the culled ray cast, answers what FirstSurfaceHit
// answers against every surface, for every sight line that ends at the marker's sphere.

#include "sim/twin.h"

#include <gtest/gtest.h>

#include <random>

#include "core/random_draws.h"
#include "sim/test_support.h"

namespace mocap::sim {
namespace {

// Random poses (every hinge and ball within a wide range), random eyes around and close to the
// body, random sight lines into each marker's sphere: where the full cast meets a surface
// before the sphere, the cone meets the same surface at the same distance; where it does not,
// neither does the cone.
TEST(SightCone, AnswersAsTheFullCastOnRandomPosesAndEyes) {
  const auto model = StandardModel(1.75);
  const mjModel* m = model->model();
  mjData* d = mj_makeData(m);
  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> unit(-1, 1), turn(-1.2, 1.2), range(0.4, 4.0);
  int hidden = 0, lines = 0;
  for (int pose = 0; pose < 12; ++pose) {
    mj_resetData(m, d);
    for (int q = 7; q < m->nq; ++q) d->qpos[q] += turn(rng);  // past the free root
    mju_normalize4(d->qpos + 3);
    for (int j = 0; j < m->njnt; ++j) {
      if (m->jnt_type[j] == mjJNT_BALL) mju_normalize4(d->qpos + m->jnt_qposadr[j]);
    }
    mj_kinematics(m, d);
    for (int view = 0; view < 20; ++view) {
      const int k = static_cast<int>(rng() % model->num_markers());
      const double r = model->marker_radius(k);
      const Eigen::Vector3d centre =
          Eigen::Map<const Eigen::Vector3d>(d->geom_xpos + 3 * model->marker_geom(k));
      const double reach = range(rng);  // draws one at a time: the same case in every build
      const Eigen::Vector3d eye = centre + reach * Draw3(unit, rng).normalized();
      const SightCone cone(m, d, eye, centre, r);
      const Eigen::Vector3d to_centre = centre - eye;
      for (int line = 0; line < 30; ++line) {
        Eigen::Vector3d offset = Draw3(unit, rng);
        offset -= offset.dot(to_centre) / to_centre.squaredNorm() * to_centre;
        offset *= r * std::abs(unit(rng)) / std::max(offset.norm(), 1e-12);
        const Eigen::Vector3d dir = (to_centre + offset).normalized();
        const double b = dir.dot(to_centre);
        const double entry =
            b - std::sqrt(std::max(0.0, b * b - (to_centre.squaredNorm() - r * r)));
        int full_geom = -1, cone_geom = -1;
        const double full = FirstSurfaceHit(m, d, eye, dir, &full_geom);
        const double culled = cone.FirstHit(eye, dir, &cone_geom);
        ++lines;
        if (full >= 0 && full < entry) {
          ++hidden;
          EXPECT_EQ(cone_geom, full_geom)
              << "pose " << pose << " view " << view << " line " << line;
          EXPECT_NEAR(culled, full, 1e-9);
        } else {
          EXPECT_TRUE(culled < 0 || culled >= entry)
              << "pose " << pose << " view " << view << " line " << line;
        }
      }
    }
  }
  mj_deleteData(d);
  // The draws must test both answers: many lines hidden, many clear.
  EXPECT_GT(hidden, lines / 10);
  EXPECT_LT(hidden, lines * 9 / 10);
}

}  // namespace
}  // namespace mocap::sim

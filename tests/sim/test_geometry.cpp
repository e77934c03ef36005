// Paths (projection, arc length) and oriented-box collisions (separating axes)
// on crafted overlaps and near misses.
#include <gtest/gtest.h>

#include <cmath>

#include "aimppi/sim/geometry.hpp"
#include "aimppi/sim/road.hpp"

namespace aimppi::sim {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(Path, ArcLengthPointsAndProjection) {
  const Path p({{0, 0}, {10, 0}, {10, 10}});
  EXPECT_DOUBLE_EQ(p.length(), 20.0);
  EXPECT_NEAR(p.point_at(15.0).y, 5.0, 1e-12);
  const Frenet f = p.project({4.0, 1.5});  // left of the first segment
  EXPECT_NEAR(f.s, 4.0, 1e-12);
  EXPECT_NEAR(f.d, 1.5, 1e-12);
  const Frenet g = p.project({11.0, 6.0});  // right of the second (heading +y)
  EXPECT_NEAR(g.s, 16.0, 1e-12);
  EXPECT_NEAR(g.d, -1.0, 1e-12);
  // Extensions beyond both ends.
  EXPECT_NEAR(p.project({-3.0, 0.5}).s, -3.0, 1e-12);
  EXPECT_NEAR(p.project({10.0, 14.0}).s, 24.0, 1e-12);
  EXPECT_NEAR(p.point_at(-2.0).x, -2.0, 1e-12);
  const Point2 w = p.to_world(5.0, 2.0);
  EXPECT_NEAR(w.x, 5.0, 1e-12);
  EXPECT_NEAR(w.y, 2.0, 1e-12);
}

TEST(Path, ArcsAndConflicts) {
  const auto arc = arc_points({0, 0}, 10.0, 0.0, 0.5 * kPi);  // left quarter circle
  const Path a(arc);
  EXPECT_NEAR(a.length(), 0.5 * kPi * 10.0, 0.05);
  EXPECT_NEAR(arc.front().x, 0.0, 1e-9);
  EXPECT_NEAR(arc.front().y, -10.0, 1e-9);
  EXPECT_NEAR(arc.back().x, 10.0, 1e-9);
  // Crossing: a vertical line through the arc.
  const Path v({{5.0, -20.0}, {5.0, 20.0}});
  const auto c = find_conflict(a, v);
  ASSERT_TRUE(c.has_value());
  EXPECT_EQ(c->kind, ConflictKind::kCross);
  EXPECT_NEAR(c->point.x, 5.0, 1e-9);
  EXPECT_NEAR(c->point.y, -std::sqrt(75.0), 0.05);
  // Merge: a path joining a straight line.
  const Path main({{-50, 0}, {50, 0}});
  const Path ramp({{-20, -5}, {0, 0}, {30, 0}});
  const auto m = find_conflict(ramp, main);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->kind, ConflictKind::kMerge);
  EXPECT_NEAR(m->point.x, 0.0, 1e-9);
  EXPECT_NEAR(m->s_b, 50.0, 1e-9);
}

TEST(BoxCollision, IdenticalAndTouchingBoxesOverlap) {
  const Box a{0, 0, 0, 4.8, 2.0};
  EXPECT_TRUE(boxes_overlap(a, a));
  EXPECT_TRUE(boxes_overlap(a, Box{4.8, 0, 0, 4.8, 2.0}));  // bumpers touch
  EXPECT_TRUE(boxes_overlap(a, Box{4.7, 0.5, 0, 4.8, 2.0}));
}

TEST(BoxCollision, NearMissesAlongEachAxis) {
  const Box a{0, 0, 0, 4.8, 2.0};
  EXPECT_FALSE(boxes_overlap(a, Box{4.81, 0, 0, 4.8, 2.0}));  // 1 cm behind the bumper
  EXPECT_FALSE(boxes_overlap(a, Box{0, 2.01, 0, 4.8, 2.0}));  // 1 cm beside
  EXPECT_NEAR(box_separation(a, Box{4.9, 0, 0, 4.8, 2.0}), 0.1, 1e-12);
  EXPECT_NEAR(box_separation(a, Box{4.7, 0, 0, 4.8, 2.0}), -0.1, 1e-12);
}

TEST(BoxCollision, RotatedBoxesNeedTheDiagonalAxis) {
  // A 2 x 2 square turned 45 degrees near the corner (2, 1) of a 4 x 2 box:
  // the axis-aligned bounding boxes overlap in both cases, but only the
  // second square's edge (x + y = 2.986 < 3) cuts the corner.
  const Box a{0, 0, 0, 4.0, 2.0};
  const Box miss{2.75, 1.75, 0.25 * kPi, 2.0, 2.0};
  const Box hit{2.70, 1.70, 0.25 * kPi, 2.0, 2.0};
  EXPECT_FALSE(boxes_overlap(a, miss));
  EXPECT_NEAR(box_separation(a, miss), (2.75 + 1.75 - std::sqrt(2.0) - 3.0) / std::sqrt(2.0), 1e-9);
  EXPECT_TRUE(boxes_overlap(a, hit));
  EXPECT_TRUE(boxes_overlap(hit, a));
}

TEST(BoxCollision, TBoneAndCrossing) {
  const Box a{0, 0, 0, 4.8, 2.0};
  EXPECT_TRUE(boxes_overlap(a, Box{0, 3.3, 0.5 * kPi, 4.8, 2.0}));   // nose 0.1 m into the side
  EXPECT_FALSE(boxes_overlap(a, Box{0, 3.5, 0.5 * kPi, 4.8, 2.0}));  // 0.1 m short
  EXPECT_TRUE(boxes_overlap(a, Box{0, 0, 0.5 * kPi, 4.8, 2.0}));     // a cross
}

TEST(Lane, LateralAwarenessCountsAVehiclePartlyInTheLane) {
  SimLane lane;
  lane.width = 3.5;
  lane.center = Path({{-100, 0}, {100, 0}});
  // Box edge at |y| - 1: the lane edge is at 1.75.
  EXPECT_FALSE(lane.box_intrudes(Box{0, 3.5, 0, 4.8, 2.0}));
  EXPECT_FALSE(lane.box_intrudes(Box{0, 2.8, 0, 4.8, 2.0}));       // 0.05 m outside
  EXPECT_TRUE(lane.box_intrudes(Box{0, 2.6, 0, 4.8, 2.0}));        // 0.15 m inside
  EXPECT_FALSE(lane.box_intrudes(Box{0, 2.6, 0, 4.8, 2.0}, 0.2));  // needs 0.2 m
}

}  // namespace
}  // namespace aimppi::sim

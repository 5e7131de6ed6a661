#include "dynojepp/io/tum_writer.h"

#include <cstdio>
#include <random>
#include <string>

#include "dynojepp/io/key_value_file.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(TumWriter, RoundTripOfRandomPoses) {
  std::mt19937 rng(3);
  std::normal_distribution<double> n(0.0, 2.0);
  std::map<int64_t, SE3d> trajectory;
  for (int64_t k : {0, 1, 2, 5, 9}) {
    Vector6d xi;
    for (int i = 0; i < 6; ++i) xi[i] = n(rng);
    trajectory[k] = SE3d::Exp(xi);
  }
  const std::string path = ::testing::TempDir() + "/tum_round_trip.tum";
  std::string error;
  ASSERT_TRUE(WriteTumFile(path, trajectory, 0.1, &error)) << error;
  const std::vector<TumPose> poses = ReadTumFile(path);
  ASSERT_EQ(poses.size(), trajectory.size());
  size_t i = 0;
  for (const auto& [k, T] : trajectory) {
    EXPECT_NEAR(poses[i].time, 0.1 * k, 1e-9);
    EXPECT_LT((poses[i].pose.translation() - T.translation()).norm(), 1e-7);
    EXPECT_LT(poses[i].pose.rotation().angularDistance(T.rotation()), 1e-7);
    ++i;
  }
  std::remove(path.c_str());
}

TEST(TumWriter, FormatIsTimestampTranslationQuaternionXyzw) {
  const SE3d T(Eigen::Quaterniond(0.5, 0.5, 0.5, 0.5),
               Eigen::Vector3d(1, 2, 3));
  const std::string text = TumText({{3, T}}, 0.5);
  EXPECT_EQ(
      text,
      "# timestamp tx ty tz qx qy qz qw\n1.500000 1 2 3 0.5 0.5 0.5 0.5\n");
}

TEST(TumWriter, MalformedLinesNameFileAndLine) {
  using ::testing::HasSubstr;
  const auto message = [](const std::string& text) {
    try {
      ParseTum(text, "t.tum");
    } catch (const ParseError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_THAT(message("# c\n0 1 2 3 0 0 0 1\n1 1 2 3 0 0 1\n"),
              HasSubstr("t.tum:3: expected 8 numbers"));
  EXPECT_THAT(message("0 1 2 x 0 0 0 1\n"),
              HasSubstr("t.tum:1: 'x' is not a number"));
  EXPECT_THAT(message("0 1 2 3 0 0 0 2\n"),
              HasSubstr("t.tum:1: quaternion norm"));
  EXPECT_THAT(message("0 1 2 3 0 0 0 1\n0 1 2 3 0 0 0 1\n"),
              HasSubstr("t.tum:2: timestamp"));
  EXPECT_THAT(message("0 nan 2 3 0 0 0 1\n"), HasSubstr("not finite"));
  EXPECT_EQ(ParseTum("\n# only comments\n", "t.tum").size(), 0u);
}

}  // namespace
}  // namespace dynojepp

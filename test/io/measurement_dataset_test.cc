#include "dynojepp/io/measurement_dataset.h"

#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "gmock/gmock.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

using ::testing::HasSubstr;

SE3d RandomPose(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vector6d xi;
  for (int i = 0; i < 6; ++i) xi[i] = n(*rng);
  return SE3d::Exp(xi);
}

MeasurementDataset MakeDataset() {
  std::mt19937 rng(42);
  std::normal_distribution<double> n(0.0, 3.0);
  MeasurementDataset d;
  d.name = "round trip";
  d.dt = 0.1;
  d.T_body_camera = RandomPose(&rng);
  d.initial_pose = RandomPose(&rng);
  d.noise.depth_sigma = 0.1;
  d.noise.lateral_sigma = 1.0 / 3.0;
  d.noise.odometry_sigma_translation = 0.01;
  d.noise.odometry_sigma_rotation = 0.005;
  d.noise.gps_sigma_position = 0.1;
  d.noise.gps_sigma_yaw = 0.02;
  d.object_ids = {3, 7};
  d.has_ground_truth = true;
  d.map = "../maps/warehouse.yaml";
  d.start = Eigen::Vector3d(1.0, -2.5, 0.3);
  d.goal = Eigen::Vector3d(10.0 / 3.0, 4.0, -M_PI);
  d.ego_radius = 0.3;
  d.ego_max_speed = 1.0;
  d.ego_max_yaw_rate = 1.5;
  d.object_radii = {{3, 0.25}, {7, 0.4}};
  for (int k = 0; k < 6; ++k) {
    DatasetFrame f;
    f.frame = 10 + k;  // ids need not start at 0
    f.time = 1.0 + 0.1 * k;
    if (k > 0) f.odometry = RandomPose(&rng);
    f.velocity = Eigen::Vector2d(n(rng), n(rng));
    for (int t = 0; t < 5; ++t) {
      const int64_t object = t < 2 ? kStaticObject : (t < 4 ? 3 : 7);
      f.points.push_back(
          {100 + t, object, Eigen::Vector3d(n(rng), n(rng), 1e-300 + n(rng))});
    }
    if (k % 2 == 0)
      f.global_pose =
          DatasetGlobalPose{Eigen::Vector3d(n(rng), n(rng), n(rng)), n(rng)};
    f.T_world_body = RandomPose(&rng);
    f.objects.push_back({3, RandomPose(&rng)});
    if (k != 3) f.objects.push_back({7, RandomPose(&rng)});
    d.frames.push_back(f);
  }
  return d;
}

// Bitwise equality of two doubles (also tells -0 from 0).
bool Same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

void ExpectSamePose(const SE3d& a, const SE3d& b) {
  double pa[7], pb[7];
  a.ToArray(pa);
  b.ToArray(pb);
  for (int i = 0; i < 7; ++i) EXPECT_TRUE(Same(pa[i], pb[i])) << i;
}

void ExpectSameVector(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(Same(a[i], b[i])) << i;
}

class MeasurementDatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = ::testing::TempDir() + "/dynojepp_dataset_" +
           std::to_string(::getpid()) + "_" +
           ::testing::UnitTest::GetInstance()->current_test_info()->name();
    std::filesystem::remove_all(dir_);
    WriteMeasurementDataset(MakeDataset(), dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::vector<std::string> Lines(const std::string& file) const {
    std::ifstream in(dir_ + "/" + file);
    std::vector<std::string> lines;
    std::string l;
    while (std::getline(in, l)) lines.push_back(l);
    return lines;
  }
  void WriteLines(const std::string& file,
                  const std::vector<std::string>& lines) const {
    std::ofstream out(dir_ + "/" + file, std::ios::trunc);
    for (const std::string& l : lines) out << l << "\n";
  }
  // Replaces 1-based line `number` of file.
  void SetLine(const std::string& file, int number, const std::string& text) {
    std::vector<std::string> lines = Lines(file);
    ASSERT_LE(number, static_cast<int>(lines.size()));
    lines[number - 1] = text;
    WriteLines(file, lines);
  }
  std::string Error() const {
    const Status s = ValidateMeasurementDataset(dir_);
    EXPECT_FALSE(s.ok());
    // The reader throws the same message.
    try {
      ReadMeasurementDataset(dir_);
      ADD_FAILURE() << "ReadMeasurementDataset accepted a corrupt dataset";
    } catch (const ParseError& e) {
      EXPECT_EQ(s.message(), e.what());
    }
    return s.message();
  }

  std::string dir_;
};

TEST_F(MeasurementDatasetTest, RoundTripIsExact) {
  const MeasurementDataset a = MakeDataset();
  const MeasurementDataset b = ReadMeasurementDataset(dir_);
  EXPECT_EQ(b.name, a.name);
  EXPECT_TRUE(Same(b.dt, a.dt));
  ExpectSamePose(b.T_body_camera, a.T_body_camera);
  ExpectSamePose(b.initial_pose, a.initial_pose);
  EXPECT_TRUE(Same(b.noise.depth_sigma, a.noise.depth_sigma));
  EXPECT_TRUE(Same(b.noise.lateral_sigma, a.noise.lateral_sigma));
  EXPECT_TRUE(Same(b.noise.odometry_sigma_translation,
                   a.noise.odometry_sigma_translation));
  EXPECT_TRUE(
      Same(b.noise.odometry_sigma_rotation, a.noise.odometry_sigma_rotation));
  EXPECT_TRUE(Same(b.noise.gps_sigma_position, a.noise.gps_sigma_position));
  EXPECT_TRUE(Same(b.noise.gps_sigma_yaw, a.noise.gps_sigma_yaw));
  EXPECT_EQ(b.object_ids, a.object_ids);
  EXPECT_TRUE(b.has_ground_truth);
  EXPECT_EQ(b.map, a.map);
  ASSERT_TRUE(b.start && b.goal);
  ExpectSameVector(*b.start, *a.start);
  ExpectSameVector(*b.goal, *a.goal);
  EXPECT_TRUE(Same(b.ego_radius, a.ego_radius));
  EXPECT_TRUE(Same(b.ego_max_speed, a.ego_max_speed));
  EXPECT_TRUE(Same(b.ego_max_yaw_rate, a.ego_max_yaw_rate));
  EXPECT_EQ(b.object_radii, a.object_radii);
  ASSERT_EQ(b.frames.size(), a.frames.size());
  for (size_t i = 0; i < a.frames.size(); ++i) {
    SCOPED_TRACE(i);
    const DatasetFrame& fa = a.frames[i];
    const DatasetFrame& fb = b.frames[i];
    EXPECT_EQ(fb.frame, fa.frame);
    EXPECT_TRUE(Same(fb.time, fa.time));
    ASSERT_EQ(fb.odometry.has_value(), fa.odometry.has_value());
    if (fa.odometry) ExpectSamePose(*fb.odometry, *fa.odometry);
    ASSERT_EQ(fb.points.size(), fa.points.size());
    for (size_t p = 0; p < fa.points.size(); ++p) {
      EXPECT_EQ(fb.points[p].track_id, fa.points[p].track_id);
      EXPECT_EQ(fb.points[p].object_id, fa.points[p].object_id);
      ExpectSameVector(fb.points[p].p_camera, fa.points[p].p_camera);
    }
    ASSERT_TRUE(fb.velocity);
    EXPECT_TRUE(Same(fb.velocity->x(), fa.velocity->x()));
    EXPECT_TRUE(Same(fb.velocity->y(), fa.velocity->y()));
    ASSERT_EQ(fb.global_pose.has_value(), fa.global_pose.has_value());
    if (fa.global_pose) {
      ExpectSameVector(fb.global_pose->p_world, fa.global_pose->p_world);
      EXPECT_TRUE(Same(fb.global_pose->yaw, fa.global_pose->yaw));
    }
    ASSERT_TRUE(fb.T_world_body);
    ExpectSamePose(*fb.T_world_body, *fa.T_world_body);
    ASSERT_EQ(fb.objects.size(), fa.objects.size());
    for (size_t o = 0; o < fa.objects.size(); ++o) {
      EXPECT_EQ(fb.objects[o].object_id, fa.objects[o].object_id);
      ExpectSamePose(fb.objects[o].T_world_object,
                     fa.objects[o].T_world_object);
    }
  }
  // Writing what was read gives the same bytes (diffable, stable).
  const std::string again = dir_ + "_again";
  WriteMeasurementDataset(b, again);
  for (const char* file : {"dataset.yaml",
                           "frames.txt",
                           "odometry.txt",
                           "points.txt",
                           "gps.txt",
                           "groundtruth.txt",
                           "objects_gt.txt"}) {
    std::ifstream x(dir_ + "/" + file), y(again + "/" + file);
    std::stringstream sx, sy;
    sx << x.rdbuf();
    sy << y.rdbuf();
    EXPECT_FALSE(sx.str().empty()) << file;
    EXPECT_EQ(sx.str(), sy.str()) << file;
  }
  std::filesystem::remove_all(again);
  EXPECT_TRUE(ValidateMeasurementDataset(dir_).ok());
}

TEST_F(MeasurementDatasetTest, NoGroundTruthNoGpsNoObjects) {
  MeasurementDataset d = MakeDataset();
  d.has_ground_truth = false;
  d.object_ids.clear();
  d.map.clear();
  d.goal.reset();
  d.object_radii.clear();
  for (DatasetFrame& f : d.frames) {
    f.velocity.reset();
    f.global_pose.reset();
    f.objects.clear();
    f.T_world_body.reset();
    for (DatasetPoint& p : f.points) p.object_id = kStaticObject;
  }
  WriteMeasurementDataset(d, dir_);
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/groundtruth.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/gps.txt"));
  EXPECT_FALSE(std::filesystem::exists(dir_ + "/velocity.txt"));
  const MeasurementDataset b = ReadMeasurementDataset(dir_);
  EXPECT_FALSE(b.has_ground_truth);
  EXPECT_TRUE(b.object_ids.empty());
  EXPECT_TRUE(b.map.empty());
  EXPECT_FALSE(b.goal);
  for (const DatasetFrame& f : b.frames) EXPECT_FALSE(f.global_pose);
}

TEST_F(MeasurementDatasetTest, WrongColumnCount) {
  // points.txt line 1 is the comment header, line 2 the first point.
  SetLine("points.txt", 3, "10 101 -1 0.5 0.25");
  EXPECT_THAT(Error(),
              HasSubstr("points.txt:3: expected 6 columns (frame track object "
                        "x y z), found 5"));
}

TEST_F(MeasurementDatasetTest, TruncatedLastLine) {
  std::vector<std::string> lines = Lines("groundtruth.txt");
  const int n = static_cast<int>(lines.size());
  lines.back() = lines.back().substr(0, lines.back().size() / 2);
  // Cut mid-number as an interrupted write would: the column count breaks.
  WriteLines("groundtruth.txt", lines);
  EXPECT_THAT(Error(),
              HasSubstr("groundtruth.txt:" + std::to_string(n) +
                        ": expected 8 columns"));
}

TEST_F(MeasurementDatasetTest, TruncatedFileMissesFrames) {
  std::vector<std::string> lines = Lines("odometry.txt");
  lines.pop_back();
  WriteLines("odometry.txt", lines);
  EXPECT_THAT(Error(),
              HasSubstr("odometry.txt: truncated: odometry of frame 15 "
                        "missing"));
}

TEST_F(MeasurementDatasetTest, VelocityMissingAFrame) {
  std::vector<std::string> lines = Lines("velocity.txt");
  lines.erase(lines.begin() + 2);  // frame 11
  WriteLines("velocity.txt", lines);
  EXPECT_THAT(Error(),
              HasSubstr("velocity.txt:3: column 1 (frame): velocity "
                        "of frame 11 missing"));
}

TEST_F(MeasurementDatasetTest, NonNumericValue) {
  SetLine("odometry.txt", 2, "11 0.1 0.2 abc 0 0 0 1");
  EXPECT_THAT(Error(),
              HasSubstr("odometry.txt:2: column 4 (tz): expected a number, "
                        "found 'abc'"));
}

TEST_F(MeasurementDatasetTest, NonFiniteValue) {
  SetLine("points.txt", 2, "10 100 -1 nan 0.5 2");
  EXPECT_THAT(Error(), HasSubstr("points.txt:2: column 4 (x): not finite"));
  SetLine("points.txt", 2, "10 100 -1 0.5 inf 2");
  EXPECT_THAT(Error(), HasSubstr("points.txt:2: column 5 (y): not finite"));
}

// Finite but beyond the documented physical bound kMaxDatasetValue (1e6):
// 1e300 would overflow to inf in a covariance or residual downstream.
TEST_F(MeasurementDatasetTest, HugeFiniteValueIsRejected) {
  SetLine("points.txt", 2, "10 100 -1 0.5 0.5 1e300");
  EXPECT_THAT(Error(),
              HasSubstr("points.txt:2: column 6 (z): '1e300' is beyond the "
                        "bound |value| <= 1e6"));
  SetLine("points.txt", 2, "10 100 -1 -1000000.5 0.5 2");
  EXPECT_THAT(Error(), HasSubstr("points.txt:2: column 4 (x): "));
  // At the bound is accepted.
  SetLine("points.txt", 2, "10 100 -1 -1000000 0.5 2");
  EXPECT_TRUE(ValidateMeasurementDataset(dir_).ok());
  SetLine("odometry.txt", 2, "11 1e300 0 0 0 0 0 1");
  EXPECT_THAT(Error(), HasSubstr("odometry.txt:2: column 2 (tx): '1e300'"));
  std::vector<std::string> lines = Lines("dataset.yaml");
  std::vector<std::string> bad = lines;
  for (std::string& l : bad) {
    if (l.rfind("depth_sigma:", 0) == 0) l = "depth_sigma: 1e300";
  }
  WriteLines("dataset.yaml", bad);
  EXPECT_THAT(Error(), HasSubstr("depth_sigma: 1e+300 is beyond the bound"));
  bad = lines;
  for (std::string& l : bad) {
    if (l.rfind("initial_pose:", 0) == 0) l = "initial_pose: 0 2e6 0 0 0 0 1";
  }
  WriteLines("dataset.yaml", bad);
  EXPECT_THAT(Error(), HasSubstr("initial_pose: 2e+06 is beyond the bound"));
  // The writer checks with the reader.
  WriteLines("dataset.yaml", lines);
  MeasurementDataset d = MakeDataset();
  d.frames[2].points[0].p_camera.z() = 1e300;
  EXPECT_THROW(WriteMeasurementDataset(d, dir_ + "_bad"),
               std::invalid_argument);
  std::filesystem::remove_all(dir_ + "_bad");
}

TEST_F(MeasurementDatasetTest, NonIntegerId) {
  SetLine("points.txt", 2, "10 100.5 -1 0.5 0.5 2");
  EXPECT_THAT(Error(),
              HasSubstr("points.txt:2: column 2 (track): expected an integer"));
}

TEST_F(MeasurementDatasetTest, FramesOutOfOrder) {
  SetLine("frames.txt", 4, "10 1.25");  // was frame 12, after frame 11
  EXPECT_THAT(Error(),
              HasSubstr("frames.txt:4: column 1 (frame): frame 10 "
                        "out of order (after frame 11)"));
}

TEST_F(MeasurementDatasetTest, FrameMissing) {
  std::vector<std::string> lines = Lines("frames.txt");
  lines.erase(lines.begin() + 3);  // frame 12
  WriteLines("frames.txt", lines);
  EXPECT_THAT(Error(),
              HasSubstr("frames.txt:4: column 1 (frame): frames 12..12 "
                        "missing"));
}

TEST_F(MeasurementDatasetTest, PointsOutOfOrder) {
  std::vector<std::string> lines = Lines("points.txt");
  // Move the first point of frame 10 after the points of frame 11.
  lines.insert(lines.begin() + 11, lines[1]);
  lines.erase(lines.begin() + 1);
  WriteLines("points.txt", lines);
  EXPECT_THAT(Error(),
              HasSubstr("points.txt:11: column 1 (frame): frame 10 "
                        "out of order (after frame 11)"));
}

TEST_F(MeasurementDatasetTest, FrameNotInFramesFile) {
  SetLine("gps.txt", 2, "99 1 2 3 0.5");
  EXPECT_THAT(Error(),
              HasSubstr("gps.txt:2: column 1 (frame): frame 99 is "
                        "not in frames.txt (10..15)"));
}

TEST_F(MeasurementDatasetTest, UnknownObjectInGroundTruth) {
  SetLine("objects_gt.txt", 3, "10 5 0 0 0 0 0 0 1");
  EXPECT_THAT(Error(),
              HasSubstr("objects_gt.txt:3: column 2 (object): unknown object "
                        "id 5 (dataset.yaml declares objects 3 7)"));
}

TEST_F(MeasurementDatasetTest, UnknownObjectInPoints) {
  SetLine("points.txt", 4, "10 102 4 0.5 0.5 2");
  EXPECT_THAT(Error(),
              HasSubstr("points.txt:4: column 3 (object): unknown object id "
                        "4"));
}

TEST_F(MeasurementDatasetTest, NonUnitQuaternion) {
  SetLine("groundtruth.txt", 3, "11 0 0 0 0 0 0.1 1");
  EXPECT_THAT(Error(),
              HasSubstr("groundtruth.txt:3: column 5 (qx qy qz qw): "
                        "quaternion is not unit (norm 1.0049"));
}

TEST_F(MeasurementDatasetTest, TrackChangesObject) {
  // Track 102 belongs to object 3; frame 11 claims it for object 7.
  std::vector<std::string> lines = Lines("points.txt");
  const int line = 2 + 5 + 2;  // header, frame 10, then the third of frame 11
  ASSERT_EQ(lines[line - 1].rfind("11 102 3 ", 0), 0u) << lines[line - 1];
  std::string l = lines[line - 1];
  l.replace(0, 9, "11 102 7 ");
  SetLine("points.txt", line, l);
  EXPECT_THAT(Error(),
              HasSubstr("points.txt:9: column 3 (object): track 102 "
                        "changes object (was 3)"));
}

TEST_F(MeasurementDatasetTest, HeaderErrors) {
  std::vector<std::string> lines = Lines("dataset.yaml");
  std::vector<std::string> bad = lines;
  for (std::string& l : bad) {
    if (l.rfind("dt:", 0) == 0) l = "dt: -1";
  }
  WriteLines("dataset.yaml", bad);
  EXPECT_THAT(Error(), HasSubstr("dataset.yaml:"));
  EXPECT_THAT(Error(), HasSubstr("dt: expected dt > 0"));
  bad = lines;
  for (std::string& l : bad) {
    if (l.rfind("T_body_camera:", 0) == 0) l = "T_body_camera: 0 0 0 0 0 0 2";
  }
  WriteLines("dataset.yaml", bad);
  EXPECT_THAT(Error(), HasSubstr("T_body_camera: quaternion is not unit"));
  bad.clear();
  for (const std::string& l : lines) {
    if (l.rfind("objects:", 0) != 0) bad.push_back(l);
  }
  WriteLines("dataset.yaml", bad);
  EXPECT_THAT(Error(), HasSubstr("dataset.yaml: missing field 'objects'"));
}

TEST_F(MeasurementDatasetTest, MissingFile) {
  std::filesystem::remove(dir_ + "/points.txt");
  EXPECT_THAT(Error(), HasSubstr("points.txt: missing"));
  std::filesystem::remove(dir_ + "/dataset.yaml");
  EXPECT_THAT(Error(), HasSubstr("dataset.yaml: missing"));
}

TEST_F(MeasurementDatasetTest, ValidatorReportsTheFirstBadLine) {
  std::vector<std::string> lines = Lines("points.txt");
  lines[6] = "11 100 -1 x 0 1";   // line 7
  lines[3] = "10 102 3 0.1 0.2";  // line 4: the first bad one
  lines[10] = "11 104 99 0 0 1";  // line 11
  WriteLines("points.txt", lines);
  const Status s = ValidateMeasurementDataset(dir_);
  ASSERT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("points.txt:4:"));
  // An earlier file is checked first: a bad frames.txt wins.
  SetLine("frames.txt", 6, "14 1.4 extra");
  EXPECT_THAT(ValidateMeasurementDataset(dir_).message(),
              HasSubstr("frames.txt:6:"));
}

TEST_F(MeasurementDatasetTest, WriterRejectsInvalidData) {
  MeasurementDataset d = MakeDataset();
  d.frames[2].points[0].p_camera.x() = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(WriteMeasurementDataset(d, dir_ + "_bad"),
               std::invalid_argument);
  d = MakeDataset();
  d.frames[3].odometry.reset();
  EXPECT_THROW(WriteMeasurementDataset(d, dir_ + "_bad"),
               std::invalid_argument);
  std::filesystem::remove_all(dir_ + "_bad");
}

TEST(DatasetConversionTest, FrameInputUsesTheHeaderNoise) {
  DatasetNoise noise;
  noise.depth_sigma = 0.2;
  noise.lateral_sigma = 0.01;
  noise.gps_sigma_yaw = 0.0;
  DatasetFrame f;
  f.frame = 3;
  f.odometry = SE3d();
  f.points.push_back({5, 2, Eigen::Vector3d(1.0, 0.0, 2.0)});
  f.global_pose = DatasetGlobalPose{Eigen::Vector3d(1, 2, 0), 0.5};
  const FrameInput in = ToFrameInput(noise, f);
  EXPECT_EQ(in.frame, 3);
  ASSERT_EQ(in.points.size(), 1u);
  // Along the ray u = (0.5, 0, 1): variance 0.04 |u|^2 + 1e-4 |u|^0 on u.
  const Eigen::Vector3d u(0.5, 0.0, 1.0);
  EXPECT_NEAR(u.dot(in.points[0].covariance * u),
              0.04 * u.squaredNorm() * u.squaredNorm() + 1e-4 * u.squaredNorm(),
              1e-12);
  EXPECT_NEAR(in.points[0].covariance(1, 1), 1e-4, 1e-15);
  ASSERT_TRUE(in.global_pose);
  EXPECT_FALSE(in.global_pose->has_yaw);
  ASSERT_TRUE(in.odometry);
  EXPECT_NEAR(in.odometry->covariance(0, 0), 1e-4, 1e-15);
}

}  // namespace
}  // namespace dynojepp

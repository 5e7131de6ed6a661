#include "dynojepp/io/vdo_dataset.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "dynojepp/frontend/synthetic_rgbd.h"
#include "gmock/gmock.h"
#include "gtest/gtest.h"
#include "opencv2/imgcodecs.hpp"

namespace dynojepp {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

constexpr double kPi = 3.14159265358979323846;

// Scratch directories under the test temp dir, removed when the test
// program ends.
class ScratchCleanup : public ::testing::Environment {
 public:
  static std::vector<std::string>& Dirs() {
    static std::vector<std::string> dirs;
    return dirs;
  }
  void TearDown() override {
    for (const std::string& dir : Dirs()) fs::remove_all(dir);
  }
};
const auto* const kCleanup =
    ::testing::AddGlobalTestEnvironment(new ScratchCleanup);

std::string ScratchDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/dynojepp_vdo_" + name + "_" +
                          std::to_string(::getpid());
  fs::remove_all(dir);
  ScratchCleanup::Dirs().push_back(dir);
  return dir;
}

SyntheticRgbdSettings ShortScene(int frames) {
  SyntheticRgbdSettings s = SyntheticRgbdSettings::Default();
  s.num_frames = frames;
  return s;
}

// Writes a short synthetic sequence for the error tests.
std::string WriteShort(const std::string& name, bool text_masks = true) {
  const std::string dir = ScratchDir(name);
  WriteSyntheticVdoSequence(SyntheticRgbdScene(ShortScene(4)), dir, text_masks);
  return dir;
}

std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// Replaces line `index` (0-based) of a text file.
void ReplaceLine(const std::string& path, int index, const std::string& line) {
  std::istringstream in(ReadText(path));
  std::string text;
  std::string l;
  for (int i = 0; std::getline(in, l); ++i)
    text += (i == index ? line : l) + "\n";
  WriteText(path, text);
}

std::string OpenError(const std::string& dir,
                      const VdoDataset::Options& options = {}) {
  try {
    VdoDataset::Open(dir, options);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

std::string LoadError(const std::string& dir, int frame) {
  try {
    VdoDataset::Open(dir).Load(frame);
  } catch (const ParseError& e) {
    return e.what();
  }
  return "";
}

double PoseError(const SE3d& a, const SE3d& b) {
  return std::max(
      (a.translation() - b.translation()).cwiseAbs().maxCoeff(),
      (a.rotation().toRotationMatrix() - b.rotation().toRotationMatrix())
          .cwiseAbs()
          .maxCoeff());
}

TEST(VdoDatasetTest, ReadsARenderedSequenceBackExactly) {
  for (const bool text_masks : {true, false}) {
    SCOPED_TRACE(text_masks ? "text masks" : "png masks");
    const SyntheticRgbdScene scene(ShortScene(12));
    const std::string dir =
        ScratchDir(text_masks ? "roundtrip_txt" : "roundtrip_png");
    WriteSyntheticVdoSequence(scene, dir, text_masks);
    const VdoDataset d = VdoDataset::Open(dir);
    ASSERT_EQ(d.size(), scene.settings().num_frames);
    EXPECT_TRUE(d.has_ground_truth());
    EXPECT_EQ(d.calibration().fx, scene.settings().fx);
    EXPECT_EQ(d.calibration().cy, scene.settings().cy);
    EXPECT_EQ(d.calibration().encoding, VdoDepthEncoding::kDepth);
    EXPECT_EQ(d.calibration().depth_map_factor, 1000.0);
    int objects_seen = 0;
    for (int k = 0; k < d.size(); ++k) {
      const SyntheticFrame truth = scene.Render(k);
      const VdoFrame f = d.Load(k);
      EXPECT_EQ(f.timestamp, truth.timestamp);
      EXPECT_LT(PoseError(f.T_world_camera, truth.T_world_camera), 1e-9);
      // Images: colour and labels bit-identical, depth the 16-bit encoding of
      // the rendered depth and within half a millimetre of it.
      EXPECT_EQ(cv::norm(f.rgb, truth.bgr, cv::NORM_INF), 0.0);
      ASSERT_EQ(f.mask.type(), CV_32SC1);
      EXPECT_EQ(cv::norm(f.mask, truth.labels, cv::NORM_INF), 0.0);
      for (int r = 0; r < f.depth_raw.rows; r += 3) {
        for (int c = 0; c < f.depth_raw.cols; c += 3) {
          const float z = truth.depth_m.at<float>(r, c);
          ASSERT_EQ(f.depth_raw.at<unsigned short>(r, c),
                    static_cast<unsigned short>(std::round(z * 1000.0)));
          ASSERT_NEAR(f.depth_m.at<float>(r, c), z, 0.5e-3 + 1e-6);
        }
      }
      ASSERT_EQ(f.objects.size(), truth.objects.size());
      for (size_t i = 0; i < f.objects.size(); ++i) {
        const VdoObjectPose& o = f.objects[i];
        const SyntheticObjectState& t = truth.objects[i];
        EXPECT_EQ(o.frame_id, k);
        EXPECT_EQ(o.object_id, t.object_id);
        EXPECT_LT(PoseError(o.T_world_object, t.T_world_object), 1e-9);
        EXPECT_EQ(o.bbox[0], t.bbox.x);
        EXPECT_EQ(o.bbox[3], t.bbox.y + t.bbox.height - 1);
        ++objects_seen;
      }
    }
    EXPECT_EQ(objects_seen, 2 * d.size());
  }
}

TEST(VdoDatasetTest, DisparityEncodingAndFirstFrameAlignment) {
  const SyntheticRgbdScene scene(ShortScene(5));
  const std::string dir = ScratchDir("disparity");
  WriteSyntheticVdoSequence(scene, dir, true, /*disparity=*/true);
  VdoDataset::Options options;
  options.align_to_first_frame = true;
  const VdoDataset d = VdoDataset::Open(dir, options);
  EXPECT_EQ(d.calibration().encoding, VdoDepthEncoding::kDisparity);
  EXPECT_EQ(d.calibration().depth_map_factor, 256.0);
  const double bf = d.calibration().bf;
  const SE3d T_0 = scene.CameraPose(0.0);
  for (int k = 0; k < d.size(); ++k) {
    const SyntheticFrame truth = scene.Render(k);
    const VdoFrame f = d.Load(k);
    EXPECT_LT(PoseError(f.T_world_camera, T_0.inverse() * truth.T_world_camera),
              1e-9);
    EXPECT_LT(PoseError(f.objects[0].T_world_object,
                        T_0.inverse() * truth.objects[0].T_world_object),
              1e-9);
    for (int r = 0; r < f.depth_m.rows; r += 7) {
      for (int c = 0; c < f.depth_m.cols; c += 7) {
        const double z = truth.depth_m.at<float>(r, c);
        // Disparity quantised to 1/256 px: dz = z^2 / bf * (0.5 / 256).
        ASSERT_NEAR(
            f.depth_m.at<float>(r, c), z, z * z / bf * 0.5 / 256 + 1e-5);
      }
    }
  }
  EXPECT_LT(PoseError(d.T_world_camera(0), SE3d()), 1e-12);
}

TEST(VdoDatasetTest, ReadsVdoSlamSettingsFiles) {
  // The keys of VDO-SLAM's example/kitti-0000-0013.yaml (values of KITTI
  // tracking 0000-0013), including lines this reader must skip.
  const std::string dir = ScratchDir("settings");
  fs::create_directories(dir);
  WriteText(dir + "/kitti.yaml",
            "%YAML:1.0\n"
            "# Camera Parameters.\n"
            "Camera.fx: 721.5377\nCamera.fy: 721.5377\n"
            "Camera.cx: 609.5593\nCamera.cy: 172.8540\n"
            "Camera.k1: 0.0\nCamera.width: 1242\nCamera.height: 375\n"
            "Camera.bf: 387.5744\nChooseData: 2\n"
            "DepthMapFactor: 256.0\n"
            "MaxTrackPointBG: 800 # 1200 1500 2000\n");
  const VdoCalibration c = VdoCalibration::Read(dir + "/kitti.yaml");
  EXPECT_EQ(c.encoding, VdoDepthEncoding::kDisparity);
  EXPECT_EQ(c.width, 1242);
  EXPECT_DOUBLE_EQ(c.ToMetres(256.0 * 38.75744), 10.0);
  EXPECT_EQ(c.ToMetres(0.0), 0.0);
  WriteText(dir + "/omd.yaml",
            "Camera.fx: 618.36\nCamera.fy: 618.59\nCamera.cx: 328.99\n"
            "Camera.cy: 237.75\nChooseData: 1\nDepthMapFactor: 1000.0\n");
  const VdoCalibration omd = VdoCalibration::Read(dir + "/omd.yaml");
  EXPECT_EQ(omd.encoding, VdoDepthEncoding::kDepth);
  EXPECT_DOUBLE_EQ(omd.ToMetres(2500), 2.5);
  WriteText(dir + "/bad.yaml",
            "Camera.fx: 1\nCamera.fy: 1\nCamera.cx: 1\n"
            "Camera.cy: 1\nDepthMapFactor: 256\n"
            "depth_encoding: disparity\n");
  try {
    VdoCalibration::Read(dir + "/bad.yaml");
    ADD_FAILURE();
  } catch (const ParseError& e) {
    EXPECT_THAT(e.what(), HasSubstr("needs Camera.bf"));
  }
}

TEST(VdoDatasetTest, KittiObjectPoseConvention) {
  // DynoSAM's KittiObjectPoseFolder: R = Ry(r1 + pi/2), so for r1 = 0 the
  // object x axis points along camera -z and its z axis along camera x.
  const SE3d T = KittiObjectPose(Eigen::Vector3d(1, 2, 3), 0.0);
  const Eigen::Matrix3d R = T.rotation().toRotationMatrix();
  EXPECT_LT((R.col(0) - Eigen::Vector3d(0, 0, -1)).norm(), 1e-15);
  EXPECT_LT((R.col(2) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-kPi + 1e-6, kPi);
  for (int i = 0; i < 100; ++i) {
    const double r1 = angle(rng);
    const Eigen::Vector3d t(angle(rng), angle(rng), angle(rng));
    Eigen::Vector3d t_back;
    double r1_back = 0.0;
    ASSERT_TRUE(ToKittiObjectPose(KittiObjectPose(t, r1), &t_back, &r1_back));
    EXPECT_NEAR(r1_back, r1, 1e-12);
    EXPECT_EQ(t_back, t);
  }
  const SE3d tilted(
      Eigen::Quaterniond(Eigen::AngleAxisd(0.1, Eigen::Vector3d::UnitX())),
      Eigen::Vector3d::Zero());
  Eigen::Vector3d t_back;
  double r1_back = 0.0;
  EXPECT_FALSE(ToKittiObjectPose(tilted, &t_back, &r1_back));
}

TEST(VdoDatasetTest, PoseLineWithFifteenNumbersNamesFileAndLine) {
  const std::string dir = WriteShort("pose15");
  ReplaceLine(dir + "/pose_gt.txt", 2, "2 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0");
  EXPECT_THAT(OpenError(dir),
              HasSubstr("pose_gt.txt:3: expected 17 numbers (frame id and "
                        "the 4x4 matrix row by row), found 16"));
  ReplaceLine(dir + "/pose_gt.txt", 2, "2 1 0 0 0 0 1 0 0 0 0 1 0 0 0");
  EXPECT_THAT(OpenError(dir), HasSubstr("pose_gt.txt:3: expected 17 numbers"));
  EXPECT_THAT(OpenError(dir), HasSubstr("found 15"));
}

TEST(VdoDatasetTest, NonNumericTokensNameFileLineAndToken) {
  {
    const std::string dir = WriteShort("nan_pose");
    ReplaceLine(dir + "/pose_gt.txt", 1, "1 1 0 0 0 0 1 0 abc 0 0 1 0 0 0 0 1");
    EXPECT_THAT(
        OpenError(dir),
        HasSubstr("pose_gt.txt:2: token 9 ('abc') is not a finite number"));
  }
  {
    const std::string dir = WriteShort("nan_object");
    ReplaceLine(
        dir + "/object_pose.txt", 0, "0 1 35 133 106 197 -1.2 1 3.5x 0");
    EXPECT_THAT(
        OpenError(dir),
        HasSubstr(
            "object_pose.txt:1: token 9 ('3.5x') is not a finite number"));
  }
  // Finite but beyond the bound (1e6): rejected, naming the token.
  {
    const std::string dir = WriteShort("huge_pose");
    ReplaceLine(
        dir + "/pose_gt.txt", 1, "1 1 0 0 1e300 0 1 0 0 0 0 1 0 0 0 0 1");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("pose_gt.txt:2: token 5 ('1e300') is beyond the "
                          "bound |value| <= 1e6"));
  }
  {
    const std::string dir = WriteShort("huge_object");
    ReplaceLine(dir + "/object_pose.txt", 0, "0 1 35 133 106 197 -1.2 1 3e7 0");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("object_pose.txt:1: token 9 ('3e7') is beyond the "
                          "bound"));
  }
  {
    const std::string dir = WriteShort("nan_time");
    ReplaceLine(dir + "/times.txt", 3, "0.3s");
    EXPECT_THAT(
        OpenError(dir),
        HasSubstr("times.txt:4: token 1 ('0.3s') is not a finite number"));
  }
  {
    const std::string dir = WriteShort("nan_mask");
    const std::string mask = dir + "/semantic/000002.txt";
    std::istringstream in(ReadText(mask));
    std::string line;
    for (int i = 0; i <= 10; ++i) std::getline(in, line);
    ReplaceLine(mask, 10, "x" + line.substr(1));
    EXPECT_THAT(LoadError(dir, 2),
                HasSubstr("semantic/000002.txt:11: token 1 ('x"));
    EXPECT_THAT(LoadError(dir, 2), HasSubstr("is not an integer"));
  }
}

TEST(VdoDatasetTest, TruncatedFilesAreReported) {
  {
    const std::string dir = WriteShort("short_pose");
    const std::string text = ReadText(dir + "/pose_gt.txt");
    WriteText(dir + "/pose_gt.txt",
              text.substr(0, text.rfind('\n', text.size() - 2) + 1));
    EXPECT_THAT(OpenError(dir), HasSubstr("pose_gt.txt: 3 poses for 4 frames"));
  }
  {
    // A line cut in the middle (a truncated download).
    const std::string dir = WriteShort("cut_pose");
    const std::string text = ReadText(dir + "/pose_gt.txt");
    WriteText(dir + "/pose_gt.txt", text.substr(0, text.size() - 20));
    EXPECT_THAT(OpenError(dir),
                HasSubstr("pose_gt.txt:4: expected 17 numbers"));
  }
  {
    const std::string dir = WriteShort("short_mask");
    const std::string mask = dir + "/semantic/000001.txt";
    const std::string text = ReadText(mask);
    WriteText(mask, text.substr(0, text.rfind('\n', text.size() - 2) + 1));
    EXPECT_THAT(LoadError(dir, 1),
                HasSubstr("semantic/000001.txt: expected 240 rows (the image "
                          "height), found 239"));
  }
  {
    const std::string dir = WriteShort("frame_id");
    ReplaceLine(dir + "/pose_gt.txt", 1, "5 1 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("pose_gt.txt:2: frame id 5, expected 1 (frame ids "
                          "must be consecutive)"));
  }
  {
    const std::string dir = WriteShort("object_frame");
    ReplaceLine(dir + "/object_pose.txt", 1, "9 1 0 0 1 1 0 0 3 0");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("object_pose.txt:2: frame id 9 outside [0, 4)"));
  }
  {
    // A sub-sequence whose ids start at 100 in both ground-truth files.
    const std::string dir = WriteShort("offset_ids");
    for (const std::string file : {"/pose_gt.txt", "/object_pose.txt"}) {
      std::istringstream in(ReadText(dir + file));
      std::string text;
      std::string line;
      while (std::getline(in, line)) {
        const size_t space = line.find(' ');
        text += std::to_string(100 + std::stoi(line.substr(0, space))) +
                line.substr(space) + "\n";
      }
      WriteText(dir + file, text);
    }
    const VdoDataset d = VdoDataset::Open(dir);
    EXPECT_EQ(d.first_frame_id(), 100);
    ASSERT_EQ(d.objects(2).size(), 2u);
    EXPECT_EQ(d.objects(2)[0].frame_id, 102);
    EXPECT_LT(PoseError(d.objects(2)[0].T_world_object,
                        VdoDataset::Open(WriteShort("offset_ref"))
                            .objects(2)[0]
                            .T_world_object),
              1e-12);
  }
  {
    const std::string dir = WriteShort("rotation");
    ReplaceLine(dir + "/pose_gt.txt", 0, "0 2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("pose_gt.txt:1: the 3x3 block is not a "
                          "rotation matrix"));
  }
}

TEST(VdoDatasetTest, MissingAndCorruptImagesAreReported) {
  {
    const std::string dir = WriteShort("missing_rgb");
    fs::remove(dir + "/image_0/000002.png");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("image_0/000002.png: missing (frame 2 of 4 listed in "
                          "times.txt)"));
  }
  {
    const std::string dir = WriteShort("missing_mask");
    fs::remove(dir + "/semantic/000003.txt");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("semantic/000003.txt (or .png): missing"));
  }
  {
    const std::string dir = WriteShort("corrupt_depth");
    WriteText(dir + "/depth/000001.png", "\x89PNG not really");
    EXPECT_THAT(LoadError(dir, 1),
                HasSubstr("depth/000001.png: cannot decode image"));
  }
  {
    const std::string dir = WriteShort("depth_8bit");
    cv::imwrite(dir + "/depth/000000.png",
                cv::Mat(240, 320, CV_8UC1, cv::Scalar(9)));
    EXPECT_THAT(
        LoadError(dir, 0),
        HasSubstr("depth/000000.png: expected a single-channel 16-bit PNG"));
  }
  {
    const std::string dir = WriteShort("depth_size");
    cv::imwrite(dir + "/depth/000000.png",
                cv::Mat(200, 320, CV_16UC1, cv::Scalar(9)));
    EXPECT_THAT(LoadError(dir, 0),
                HasSubstr("depth/000000.png: image is 320x200 but "
                          "image_0/000000.png is 320x240"));
  }
  {
    const std::string dir = WriteShort("no_calibration");
    fs::remove(dir + "/calibration.yaml");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("calibration.yaml: cannot open file"));
  }
  {
    const std::string dir = WriteShort("calibration_field");
    ReplaceLine(dir + "/calibration.yaml", 2, "Camera.fx: fast");
    EXPECT_THAT(OpenError(dir),
                HasSubstr("calibration.yaml:3: Camera.fx: expected "
                          "a finite number, got 'fast'"));
  }
}

TEST(VdoDatasetTest, MaskOfTheWrongSizeIsReported) {
  {
    const std::string dir = WriteShort("mask_width");
    const std::string mask = dir + "/semantic/000002.txt";
    std::istringstream in(ReadText(mask));
    std::string line;
    for (int i = 0; i <= 6; ++i) std::getline(in, line);
    ReplaceLine(mask, 6, line.substr(0, line.rfind(' ')));  // one label short
    EXPECT_THAT(LoadError(dir, 2),
                HasSubstr("semantic/000002.txt:7: expected 320 labels (the "
                          "image width), found 319"));
  }
  {
    const std::string dir = WriteShort("mask_rows");
    const std::string mask = dir + "/semantic/000000.txt";
    WriteText(mask, ReadText(mask) + std::string(320 * 2 - 1, '0') + "\n");
    EXPECT_THAT(LoadError(dir, 0),
                HasSubstr("semantic/000000.txt:241: more than "
                          "240 rows"));
  }
  {
    const std::string dir = WriteShort("mask_png", /*text_masks=*/false);
    EXPECT_NO_THROW(VdoDataset::Open(dir).Load(0));
    cv::imwrite(dir + "/semantic/000001.png",
                cv::Mat(240, 300, CV_16UC1, cv::Scalar(0)));
    EXPECT_THAT(LoadError(dir, 1),
                HasSubstr("semantic/000001.png: mask is 300x240 "
                          "but image_0/000001.png is 320x240"));
  }
}

TEST(VdoDatasetTest, MotionFolderAndMissingGroundTruth) {
  const std::string dir = WriteShort("motion");
  fs::rename(dir + "/semantic", dir + "/motion");
  fs::remove(dir + "/pose_gt.txt");
  fs::remove(dir + "/object_pose.txt");
  EXPECT_THAT(OpenError(dir), HasSubstr("pose_gt.txt: cannot open file"));
  VdoDataset::Options options;
  options.require_ground_truth = false;
  const VdoDataset d = VdoDataset::Open(dir, options);
  EXPECT_FALSE(d.has_ground_truth());
  const VdoFrame f = d.Load(3);
  EXPECT_FALSE(f.has_pose);
  EXPECT_FALSE(f.mask.empty());
  options.mask_folder = "semantic";
  EXPECT_THAT(OpenError(dir, options), HasSubstr("missing mask folder"));
}

}  // namespace
}  // namespace dynojepp

// Reader and writer for the sequence layout of VDO-SLAM (halajun/VDO_SLAM,
// KittiSequenceDataProvider) and DynoSAM's KITTI loader (ACFR-RPG/DynOSAM,
// KittiDataProvider.hpp), used there for KITTI tracking and the Oxford
// Multimotion Dataset demo sequences:
//
//   <root>/image_0/000000.png   RGB (8-bit, 1/3/4 channels), 6-digit names
//   <root>/depth/000000.png     16-bit depth; encoding, see below
//   <root>/semantic/000000.txt  instance mask: one text row per image row,
//     (or motion/000000.txt)    whitespace-separated integer labels, 0 =
//                               background; a 16-bit or 8-bit PNG
//                               (000000.png) is accepted instead
//   <root>/pose_gt.txt          "frame r11 r12 r13 t1 r21 r22 r23 t2 r31 r32
//                               r33 t3 0 0 0 1": T_world_camera (the camera
//                               pose; VDO-SLAM inverts it to get T_cw)
//   <root>/object_pose.txt      "frame object B1 B2 B3 B4 t1 t2 t3 r1"
//   <root>/times.txt            one timestamp (s) a line; defines the frames
//   <root>/calibration.yaml     intrinsics (see VdoCalibration)
//
// Depth encodings (VdoCalibration::encoding):
//  * kDepth: z = value / DepthMapFactor (OMD and VDO-SLAM's omd.yaml: 1000,
//    i.e. millimetres);
//  * kDisparity: KITTI's depth/ folder holds disparity * DepthMapFactor
//    (256), converted as VDO-SLAM and DynoSAM do: z = bf / (value /
//    DepthMapFactor), bf = baseline * fx (Camera.bf, 387.5744 for KITTI
//    tracking 0000-0013). 0 is invalid in both.
//
// object_pose.txt (KITTI tracking label convention, read as DynoSAM's
// KittiObjectPoseFolder does): B1..B4 the 2D box (left, top, right, bottom,
// pixels); t the object location in the camera frame of that frame (for
// KITTI labels the bottom centre of the 3D box, not its centroid); r1 the
// rotation about the camera y axis. The pose is
//   T_camera_object = [Ry(r1 + pi/2) | t],   T_world_object =
//   T_world_camera * T_camera_object,
// Ry(a) = [[cos a, 0, sin a], [0, 1, 0], [-sin a, 0, cos a]]. The +pi/2 is
// VDO-SLAM's/DynoSAM's; it makes the object x axis the direction of travel
// for KITTI's rotation_y convention.
//
// calibration.yaml uses VDO-SLAM's settings keys, so a VDO-SLAM settings
// file (example/kitti-0000-0013.yaml, omd.yaml) can be passed as is:
// Camera.fx, Camera.fy, Camera.cx, Camera.cy (required), Camera.width,
// Camera.height, Camera.bf, DepthMapFactor (required), and the encoding from
// "depth_encoding: depth|disparity" or else VDO-SLAM's "ChooseData" (2 =
// KITTI = disparity, otherwise depth).
//
// Every malformed file throws ParseError naming the file and, for text
// files, the line (and the token where it helps).
#ifndef DYNOJEPP_IO_VDO_DATASET_H_
#define DYNOJEPP_IO_VDO_DATASET_H_

#include <string>
#include <vector>

#include "Eigen/Core"
#include "dynojepp/geometry/se3.h"
#include "dynojepp/io/key_value_file.h"
#include "opencv2/core.hpp"

namespace dynojepp {

enum class VdoDepthEncoding { kDepth, kDisparity };

struct VdoCalibration {
  double fx = 0.0;
  double fy = 0.0;
  double cx = 0.0;
  double cy = 0.0;
  int width = 0;   // 0 = not given
  int height = 0;  // 0 = not given
  double depth_map_factor = 1000.0;
  VdoDepthEncoding encoding = VdoDepthEncoding::kDepth;
  double bf = 0.0;  // baseline * fx, needed for kDisparity

  // Reads a VDO-SLAM-style settings file (see the header comment).
  static VdoCalibration Read(const std::string& path);
  void Write(const std::string& path) const;

  // Metres for one raw 16-bit depth value (0 if invalid).
  double ToMetres(double raw) const;
  // The raw 16-bit value that encodes z metres (0 if z is invalid or does
  // not fit in 16 bits).
  unsigned short ToRaw(double z) const;
};

struct VdoObjectPose {
  int frame_id = 0;  // as in the file (see VdoDataset::first_frame_id)
  int object_id = 0;
  double bbox[4] = {0, 0, 0, 0};  // B1..B4: left, top, right, bottom
  Eigen::Vector3d t_camera = Eigen::Vector3d::Zero();  // KITTI location
  double r1 = 0.0;                                     // KITTI rotation_y
  SE3d T_camera_object;                                // [Ry(r1 + pi/2) | t]
  SE3d T_world_object;  // T_world_camera * T_camera_object
};

// The KITTI object-pose convention, both ways.
SE3d KittiObjectPose(const Eigen::Vector3d& t_camera, double r1);
// False if T_camera_object's rotation is not about the camera y axis (to
// within tolerance on the matrix entries), in which case the format cannot
// hold it.
bool ToKittiObjectPose(const SE3d& T_camera_object,
                       Eigen::Vector3d* t_camera,
                       double* r1,
                       double tolerance = 1e-9);

struct VdoFrame {
  int index = 0;
  double timestamp = 0.0;
  cv::Mat rgb;        // as stored (cv::imread order: BGR)
  cv::Mat depth_raw;  // CV_16UC1 as stored
  cv::Mat depth_m;    // CV_32FC1 metres, 0 = invalid
  cv::Mat mask;       // CV_32SC1 instance labels (empty if masks not loaded)
  bool has_pose = false;
  SE3d T_world_camera;
  std::vector<VdoObjectPose> objects;
};

class VdoDataset {
 public:
  struct Options {
    // "semantic" or "motion" (DynoSAM's MaskType::SEMANTIC_INSTANCE /
    // MOTION); empty: "semantic" if it exists, else "motion".
    std::string mask_folder;
    // Empty: <root>/calibration.yaml.
    std::string calibration_path;
    // DynoSAM aligns the camera trajectory so that frame 0 is the identity
    // (T <- T_0^{-1} T, applied to object poses too); VDO-SLAM keeps it.
    bool align_to_first_frame = false;
    // Without ground truth pose_gt.txt / object_pose.txt may be absent.
    bool require_ground_truth = true;
    bool load_masks = true;
  };

  // Reads the text files and checks that every frame's image files exist.
  static VdoDataset Open(const std::string& root, const Options& options);
  static VdoDataset Open(const std::string& root) {
    return Open(root, Options());
  }

  int size() const { return static_cast<int>(timestamps_.size()); }
  const std::string& root() const { return root_; }
  const VdoCalibration& calibration() const { return calibration_; }
  bool has_ground_truth() const { return !poses_.empty(); }
  // The frame id on the first line of pose_gt.txt. Frame i of the sequence
  // (the i-th line of times.txt, image 00000i.png) has id first_frame_id + i
  // in pose_gt.txt and object_pose.txt; the ids must be consecutive. (Both
  // reference loaders ignore pose_gt.txt's ids and index object_pose.txt by
  // id, i.e. they assume first_frame_id = 0.)
  int first_frame_id() const { return first_frame_id_; }
  double timestamp(int i) const { return timestamps_.at(i); }
  const SE3d& T_world_camera(int i) const { return poses_.at(i); }
  const std::vector<VdoObjectPose>& objects(int i) const {
    return objects_.at(i);
  }
  // Reads the images of frame i (throws ParseError naming the file).
  VdoFrame Load(int i) const;

  // Paths of frame i's files.
  std::string RgbPath(int i) const;
  std::string DepthPath(int i) const;
  std::string MaskPath(int i) const;  // the .txt or .png that exists

 private:
  std::string root_;
  Options options_;
  std::string mask_dir_;
  VdoCalibration calibration_;
  int first_frame_id_ = 0;
  std::vector<double> timestamps_;
  std::vector<SE3d> poses_;
  std::vector<std::vector<VdoObjectPose>> objects_;
};

// Reads a text instance mask of the given size (VDO-SLAM format).
cv::Mat ReadVdoTextMask(const std::string& path, int width, int height);

// Writes a sequence in the layout above, frame by frame; Finish() writes the
// text files. Numbers are written with 17 significant digits so that a
// sequence reads back bit-exactly up to the quaternion conversion.
class VdoSequenceWriter {
 public:
  struct Options {
    bool text_masks = true;  // semantic/*.txt, else 16-bit semantic/*.png
    std::string mask_folder = "semantic";
  };
  VdoSequenceWriter(const std::string& root,
                    const VdoCalibration& calibration,
                    const Options& options);
  VdoSequenceWriter(const std::string& root, const VdoCalibration& calibration)
      : VdoSequenceWriter(root, calibration, Options()) {}

  // Frames must come in order 0, 1, 2, ... . depth_m is CV_32FC1 metres
  // (<= 0 invalid), labels CV_32SC1. Object poses are given as
  // T_camera_object and must be rotations about the camera y axis.
  void WriteFrame(double timestamp,
                  const cv::Mat& bgr,
                  const cv::Mat& depth_m,
                  const cv::Mat& labels,
                  const SE3d& T_world_camera,
                  const std::vector<VdoObjectPose>& objects);
  void Finish();

 private:
  std::string root_;
  VdoCalibration calibration_;
  Options options_;
  int frames_ = 0;
  std::string times_;
  std::string poses_;
  std::string object_poses_;
};

}  // namespace dynojepp

#endif  // DYNOJEPP_IO_VDO_DATASET_H_

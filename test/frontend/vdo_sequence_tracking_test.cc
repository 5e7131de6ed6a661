// End to end, as a user runs it: a sequence written in the VDO-SLAM layout,
// read back with VdoDataset, tracked with RgbdFrontend, and checked against
// the ground truth read from pose_gt.txt / object_pose.txt.
#include <unistd.h>

#include <filesystem>
#include <map>
#include <string>

#include "dynojepp/frontend/rgbd_frontend.h"
#include "dynojepp/frontend/synthetic_rgbd.h"
#include "dynojepp/frontend/track_consistency.h"
#include "dynojepp/io/vdo_dataset.h"
#include "gtest/gtest.h"

namespace dynojepp {
namespace {

TEST(VdoSequenceTrackingTest, TracksALoadedSequenceConsistently) {
  for (const bool disparity : {false, true}) {
    SCOPED_TRACE(disparity ? "disparity" : "depth");
    SyntheticRgbdSettings settings = SyntheticRgbdSettings::Default();
    settings.num_frames = 12;
    const std::string dir = ::testing::TempDir() + "/dynojepp_track_" +
                            std::to_string(disparity) + "_" +
                            std::to_string(::getpid());
    std::filesystem::remove_all(dir);
    WriteSyntheticVdoSequence(
        SyntheticRgbdScene(settings), dir, true, disparity);

    const VdoDataset dataset = VdoDataset::Open(dir);
    PinholeCamera camera;
    camera.fx = dataset.calibration().fx;
    camera.fy = dataset.calibration().fy;
    camera.cx = dataset.calibration().cx;
    camera.cy = dataset.calibration().cy;
    RgbdFrontend frontend(camera);
    TrackConsistency consistency;
    for (int k = 0; k < dataset.size(); ++k) {
      const VdoFrame f = dataset.Load(k);
      const FrontendObservations obs =
          frontend.Process(f.rgb, f.depth_m, f.mask);
      EXPECT_GE(frontend.last_stats().static_tracks, 120);
      EXPECT_GE(frontend.last_stats().object_tracks, 50);
      std::map<int, SE3d> objects;
      for (const VdoObjectPose& o : f.objects)
        objects[o.object_id] = o.T_world_object;
      consistency.AddFrame(obs, f.T_world_camera, objects);
    }
    std::filesystem::remove_all(dir);
    // 12 frames: shorter tracks than the 30-frame test, so tighter bounds.
    // Measured (both encodings): median 4.7 mm static / 5.9 mm objects, p95
    // 3.3 cm / 4.0 cm. Disparity quantisation (1/512 px, bf = 125 px m) adds
    // < 0.5 mm at 5 m.
    for (const ConsistencyStats& s :
         {consistency.StaticStats(), consistency.ObjectStats()}) {
      EXPECT_GT(s.observations, 800);
      EXPECT_LT(s.median_m, 0.01);
      EXPECT_LT(s.p95_m, 0.05);
    }
  }
}

}  // namespace
}  // namespace dynojepp

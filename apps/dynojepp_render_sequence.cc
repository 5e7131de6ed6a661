// Renders the synthetic RGB-D reference scene (frontend/synthetic_rgbd.h)
// into a directory in the VDO-SLAM / DynoSAM layout and reports the render
// time per frame.
#include <chrono>
#include <cstdio>
#include <exception>

#include "dynojepp/frontend/synthetic_rgbd.h"
#include "gflags/gflags.h"

DEFINE_string(out, "out/synthetic_sequence", "output directory");
DEFINE_int32(frames, 30, "number of frames");
DEFINE_int32(width, 320, "image width (intrinsics scale with it)");
DEFINE_int32(supersampling, 2, "sub-pixel rays per axis for colour");
DEFINE_bool(disparity,
            false,
            "write KITTI-style disparity * 256 instead of "
            "depth in millimetres");
DEFINE_bool(png_masks, false, "write 16-bit PNG masks instead of text masks");

int main(int argc, char** argv) {
  gflags::SetUsageMessage(
      "Render a synthetic RGB-D sequence (VDO-SLAM layout)");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  try {
    dynojepp::SyntheticRgbdSettings settings =
        dynojepp::SyntheticRgbdSettings::Default();
    const double scale = static_cast<double>(FLAGS_width) / settings.width;
    settings.width = FLAGS_width;
    settings.height = static_cast<int>(settings.height * scale + 0.5);
    settings.fx *= scale;
    settings.fy *= scale;
    settings.cx = (settings.width - 1) / 2.0;
    settings.cy = (settings.height - 1) / 2.0;
    settings.num_frames = FLAGS_frames;
    settings.supersampling = FLAGS_supersampling;
    const dynojepp::SyntheticRgbdScene scene(settings);
    // Render alone first (timed), then render again while writing.
    auto start = std::chrono::steady_clock::now();
    for (int k = 0; k < settings.num_frames; ++k) scene.Render(k);
    const double render_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    start = std::chrono::steady_clock::now();
    const int n = dynojepp::WriteSyntheticVdoSequence(
        scene, FLAGS_out, !FLAGS_png_masks, FLAGS_disparity);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start)
            .count();
    std::printf(
        "wrote %d frames (%dx%d) to %s: %.1f ms per frame to render, "
        "%.1f ms per frame to render and write\n",
        n,
        settings.width,
        settings.height,
        FLAGS_out.c_str(),
        1e3 * render_s / n,
        1e3 * seconds / n);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}

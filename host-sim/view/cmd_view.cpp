// host-sim view OUTDIR --out view.html: the 3D viewer page of a run (host-sim/view/README.md).
#include <cstdio>
#include <string>

#include "commands.hpp"
#include "io/cli.hpp"
#include "io/text_file.hpp"
#include "view/view_data.hpp"
#include "view/view_page.hpp"

namespace bracelet::hostsim {

int cmd_view(int argc, char** argv) {
  const char* usage =
      "usage: host-sim view OUTDIR --out VIEW.html [--recording DIR] [--method M | --estimate F]\n"
      "         [--rate HZ] [--max-frames N] [--title TEXT]\n"
      "  Writes one self-contained HTML page (no network) showing a run in 3D: the estimate (arm:\n"
      "  the shoulder, both units and the segments through them; tag: its path and body axes),\n"
      "  the reference as a grey ghost, the anchors, play/pause and a time slider, and the\n"
      "  per-axis error against time.\n"
      "  OUTDIR: what run-recording (estimate.csv) or run-bundle (motionN/<method>.csv) wrote;\n"
      "  estimate.csv t_s,ua_x,ua_y,ua_z,fa_x,fa_y,fa_z (arm) or t_s,x,y,z,qw,qx,qy,qz (tag).\n"
      "  --recording DIR: the recording folder the run read: anchors.csv, arm.json (arm) and\n"
      "    reference.csv[.xz] for the anchors, the shoulder and the ghost; without it only the\n"
      "    estimate is shown.\n"
      "  --method M: OUTDIR/M.csv (a run-bundle motion folder); --estimate F: that file.\n"
      "  --rate HZ: frames per second of the page (default 25); --max-frames N: at most N frames,\n"
      "    a longer run is shown at a lower rate (default 3000); --title: the page's title.\n";
  std::string out_dir, out, recording, estimate, method;
  view::ViewOptions opt;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has = i + 1 < argc;
    if (a == "--help" || a == "-h") {
      std::fputs(usage, stdout);
      return 0;
    } else if (a == "--out" && has) {
      out = argv[++i];
    } else if (a == "--recording" && has) {
      recording = argv[++i];
    } else if (a == "--method" && has) {
      method = argv[++i];
    } else if (a == "--estimate" && has) {
      estimate = argv[++i];
    } else if (a == "--title" && has) {
      opt.title = argv[++i];
    } else if (a == "--rate" && has) {
      if (!parse_number(argv[++i], opt.rate_hz) || !(opt.rate_hz > 0) || opt.rate_hz > 1000) {
        std::fprintf(stderr, "view: --rate '%s': not a number in (0, 1000] Hz\n", argv[i]);
        return 2;
      }
    } else if (a == "--max-frames" && has) {
      std::uint64_t n = 0;
      if (!parse_u64(argv[++i], n) || n < 2 || n > 1000000) {
        std::fprintf(stderr, "view: --max-frames '%s': not a count in 2..1000000\n", argv[i]);
        return 2;
      }
      opt.max_frames = static_cast<std::size_t>(n);
    } else if (!a.empty() && a[0] != '-' && out_dir.empty()) {
      out_dir = a;
    } else {
      std::fprintf(stderr, "view: unknown or incomplete argument '%s'\n%s", a.c_str(), usage);
      return 2;
    }
  }
  if ((out_dir.empty() && estimate.empty()) || out.empty() ||
      (!method.empty() && !estimate.empty())) {
    std::fputs(usage, stderr);
    return 2;
  }
  if (estimate.empty())
    estimate = out_dir + "/" + (method.empty() ? std::string("estimate") : method) + ".csv";
  if (opt.title.empty())
    opt.title = "bracelet: " + (method.empty() ? estimate : out_dir + " (" + method + ")");

  std::string error;
  view::ViewInput in;
  if (!view::read_view_estimate(estimate, in, error) ||
      (!recording.empty() && !view::read_view_recording(recording, in, error))) {
    std::fprintf(stderr, "view: %s\n", error.c_str());
    return 1;
  }
  const view::ViewFrames frames = view::make_frames(in, opt);
  const view::ViewRmse rmse = view::view_rmse(in, opt.ref_max_gap_s);
  const std::string html = view::view_page_html(in, frames, rmse, opt);
  if (!write_text_file(out, html, error)) {
    std::fprintf(stderr, "view: %s\n", error.c_str());
    return 1;
  }
  std::printf(
      "view: %s (%s mode, %zu estimate rows -> %zu frames at %.2f Hz, %zu anchors%s): %s, "
      "%zu bytes\n",
      estimate.c_str(), view::to_string(in.mode), in.estimate.t_s.size(), frames.count,
      1.0 / frames.dt_s, in.anchors.size(),
      in.reference.t_s.empty() ? ", no reference" : ", reference", out.c_str(), html.size());
  if (rmse.samples > 0) {
    const bool arm = in.mode == view::ViewMode::kArm;
    std::printf("  %-10s RMSE x y z [cm] %.4f %.4f %.4f (%zu rows)\n", arm ? "upper_arm" : "tag",
                rmse.a_cm[0], rmse.a_cm[1], rmse.a_cm[2], rmse.samples);
    if (arm)
      std::printf("  %-10s RMSE x y z [cm] %.4f %.4f %.4f\n", "forearm", rmse.b_cm[0], rmse.b_cm[1],
                  rmse.b_cm[2]);
  }
  return 0;
}

}  // namespace bracelet::hostsim

// Calibration against the virtual studio's truth, through the commands a studio runs: the
// 8-camera rig (config/rig-studio8.json) records per-camera intrinsics images and a calibration
// take; `calibrate intrinsics` runs per camera, `calibrate extrinsics` on the take; the
// recovered rig is compared with the true one.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/fileio.h"
#include "core/rig.h"
#include "tests/capture/calibrate/synthetic.h"
#include "tests/support/test_support.h"

namespace mugen::calib {
namespace {

namespace fs = std::filesystem;

std::string captureBin() { return mugen::test::binDir() + "/capture/mugen-capture"; }

void run(const std::string& cmd) {
  std::string out;
  const int rc = mugen::test::runCommand(cmd + " 2>&1", &out);
  ASSERT_EQ(rc, 0) << cmd << "\n" << out;
  std::printf("%s", out.c_str());
}

TEST(CalibrationIntegration, StudioRig8IntrinsicsAndExtrinsics) {
  mugen::test::TempDir dir;
  const std::string rig_path = mugen::test::sourceDir() + "/config/rig-studio8.json";
  const std::string board = "checker:9x6:0.1";
  const Rig truth = Rig::load(rig_path);
  ASSERT_EQ(truth.cameras.size(), 8u);
  run(captureBin() + " record-calibration --rig " + rig_path + " --board " + board + " --out " +
      dir.str("take") + " --poses 16 --intrinsics-images " + dir.str("intr") +
      " --views 8 --noise 1 --seed 3");
  fs::create_directories(dir.str("cams"));
  for (const Camera& cam : truth.cameras)
    ASSERT_NO_FATAL_FAILURE(run(captureBin() + " calibrate intrinsics --images " +
                                dir.str("intr/" + cam.name) + " --board " + board + " --out " +
                                dir.str("cams/" + cam.name + ".json") + " --report " +
                                dir.str("cams/" + cam.name + ".report.json")));
  ASSERT_NO_FATAL_FAILURE(run(captureBin() + " calibrate extrinsics --take " + dir.str("take") +
                              " --board " + board + " --intrinsics " + dir.str("cams") +
                              " --out " + dir.str("rig.json") + " --report " +
                              dir.str("report.json")));
  const Rig rig = Rig::load(dir.str("rig.json"));
  const nlohmann::json report = readJsonFile(dir.str("report.json"));
  ASSERT_EQ(rig.cameras.size(), truth.cameras.size());
  EXPECT_TRUE(fs::file_size(report.at("top_view_png").get<std::string>()) > 10000);
  ASSERT_TRUE(rig.capture_volume.has_value());

  double worst_f = 0, worst_pp = 0, worst_c = 0, worst_r = 0, worst_rms = 0;
  double worst_f_intr = 0, worst_pp_intr = 0;
  for (size_t i = 0; i < truth.cameras.size(); ++i) {
    const Camera& t = truth.cameras[i];
    const Camera& e = rig.cameras[i];
    ASSERT_EQ(e.name, t.name);
    const Camera intr = Rig::load(dir.str("cams/" + t.name + ".json")).cameras.at(0);
    const double df = std::max(std::abs(e.fx / t.fx - 1), std::abs(e.fy / t.fy - 1));
    const double dpp = std::hypot(e.cx - t.cx, e.cy - t.cy);
    const double df_i = std::max(std::abs(intr.fx / t.fx - 1), std::abs(intr.fy / t.fy - 1));
    const double dpp_i = std::hypot(intr.cx - t.cx, intr.cy - t.cy);
    const double dc = (e.center() - t.center()).norm();
    const double dr = synth::rotationAngleDeg(e.cam_from_world.linear(), t.cam_from_world.linear());
    const double rms = report["cameras"][i]["rms_px"].get<double>();
    const double intr_rms = readJsonFile(dir.str("cams/" + t.name + ".report.json"))["rms_px"];
    std::printf(
        "%s: intrinsics step: focal %+.4f %%, pp %.3f px, RMS %.3f px | rig: focal %+.4f %%, pp "
        "%.3f px, centre %.3f mm, rotation %.4f deg, RMS %.3f px over %d views\n",
        t.name.c_str(), 100 * df_i, dpp_i, intr_rms, 100 * df, dpp, 1000 * dc, dr, rms,
        report["cameras"][i]["views"].get<int>());
    worst_f = std::max(worst_f, df);
    worst_pp = std::max(worst_pp, dpp);
    worst_f_intr = std::max(worst_f_intr, df_i);
    worst_pp_intr = std::max(worst_pp_intr, dpp_i);
    worst_c = std::max(worst_c, dc);
    worst_r = std::max(worst_r, dr);
    worst_rms = std::max(worst_rms, rms);
  }
  std::printf("worst: intrinsics step focal %.4f %% pp %.3f px; rig focal %.4f %% pp %.3f px, "
              "centre %.3f mm, rotation %.4f deg, RMS %.3f px (all views %.3f px)\n",
              100 * worst_f_intr, worst_pp_intr, 100 * worst_f, worst_pp, 1000 * worst_c, worst_r,
              worst_rms, report["rms_px"].get<double>());
  RecordProperty("worst_focal_percent", std::to_string(100 * worst_f));
  RecordProperty("worst_pp_px", std::to_string(worst_pp));
  RecordProperty("worst_centre_mm", std::to_string(1000 * worst_c));
  RecordProperty("worst_rotation_deg", std::to_string(worst_r));
  RecordProperty("worst_rms_px", std::to_string(worst_rms));
  // The calibration bars (docs/calibration.md, "Accuracy on the virtual studio").
  EXPECT_LT(worst_f_intr, 0.005);
  EXPECT_LT(worst_pp_intr, 2.0);
  EXPECT_LT(worst_f, 0.005);
  EXPECT_LT(worst_pp, 2.0);
  EXPECT_LT(worst_c, 0.005);
  EXPECT_LT(worst_r, 0.2);
  EXPECT_LE(worst_rms, 0.3);
}

}  // namespace
}  // namespace mugen::calib

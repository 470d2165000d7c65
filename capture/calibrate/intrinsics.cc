#include "capture/calibrate/intrinsics.h"

#include <spdlog/spdlog.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <optional>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <sstream>

#include "core/camera_cv.h"
#include "core/camera_json.h"
#include "core/error.h"
#include "core/progress.h"

namespace mugen::calib {

namespace fs = std::filesystem;

namespace {

std::string where(const IntrinsicsOptions& o) {
  return "camera " + (o.camera_name.empty() ? std::string("(unnamed)") : o.camera_name);
}

struct CvRun {
  cv::Mat k, dist;
  std::vector<double> per_view;
  double rms = 0;
};

CvRun runCalibrateCamera(const std::vector<const BoardView*>& views, int width, int height,
                         const BoardSpec& board) {
  std::vector<std::vector<cv::Point3f>> obj(views.size());
  std::vector<std::vector<cv::Point2f>> img(views.size());
  const auto pts = board.objectPoints();
  for (size_t v = 0; v < views.size(); ++v) {
    for (const auto& p : pts) obj[v].emplace_back(p.x(), p.y(), p.z());
    for (const auto& c : views[v]->corners) img[v].emplace_back(c.x(), c.y());
  }
  CvRun run;
  std::vector<cv::Mat> rvecs, tvecs;
  cv::Mat std_in, std_ex, per_view;
  run.rms = cv::calibrateCamera(
      obj, img, cv::Size(width, height), run.k, run.dist, rvecs, tvecs, std_in, std_ex, per_view,
      0, cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS, 200, 1e-12));
  for (int i = 0; i < per_view.rows; ++i) run.per_view.push_back(per_view.at<double>(i));
  return run;
}

}  // namespace

IntrinsicsResult calibrateFromViews(const std::vector<BoardView>& views, int width, int height,
                                    const BoardSpec& board, const IntrinsicsOptions& o) {
  const std::string w = where(o);
  board.validate(w + ": board");
  MUGEN_CHECK(width > 0 && height > 0, w, "image size " << width << "x" << height);
  std::vector<const BoardView*> use;
  for (const BoardView& v : views) {
    MUGEN_CHECK(static_cast<int>(v.corners.size()) == board.cornerCount(), w,
                v.source << ": " << v.corners.size() << " corners, the board has "
                         << board.cornerCount());
    use.push_back(&v);
  }
  MUGEN_CHECK(static_cast<int>(use.size()) >= o.min_views, w,
              "the board was found in " << use.size() << " views; calibration needs at least "
                                        << o.min_views);
  CvRun run = runCalibrateCamera(use, width, height, board);
  // One pass of outlier removal: a view with a mis-ordered or smeared detection pulls the whole
  // solution, and its error stands out against the others.
  {
    std::vector<double> sorted = run.per_view;
    std::sort(sorted.begin(), sorted.end());
    const double median = sorted[sorted.size() / 2];
    const double limit = std::max(1.0, o.outlier_factor * median);
    std::vector<const BoardView*> kept;
    for (size_t i = 0; i < use.size(); ++i)
      if (run.per_view[i] <= limit) kept.push_back(use[i]);
      else
        spdlog::warn("{}: view {} dropped: reprojection RMS {:.3f} px (median {:.3f})", w,
                     use[i]->source, run.per_view[i], median);
    if (kept.size() != use.size() && static_cast<int>(kept.size()) >= o.min_views) {
      use = kept;
      run = runCalibrateCamera(use, width, height, board);
    }
  }
  IntrinsicsResult r;
  r.camera = cameraFromCv(o.camera_name, cv::Size(width, height), run.k, run.dist,
                          cv::Mat::zeros(3, 1, CV_64F), cv::Mat::zeros(3, 1, CV_64F), w);
  r.rms_px = run.rms;
  r.used_views = static_cast<int>(use.size());
  std::map<const BoardView*, double> err;
  for (size_t i = 0; i < use.size(); ++i) err[use[i]] = run.per_view[i];
  const int gx = 8, gy = 6;
  std::vector<bool> cells(gx * gy, false);
  for (const BoardView& v : views) {
    ViewResult vr;
    vr.source = v.source;
    vr.status = DetectStatus::kFound;
    auto it = err.find(&v);
    if (it != err.end()) {
      vr.used = true;
      vr.rms_px = it->second;
      for (const auto& c : v.corners) {
        r.corner_box.extend(c);
        const int cx = std::clamp(static_cast<int>(c.x() * gx / width), 0, gx - 1);
        const int cy = std::clamp(static_cast<int>(c.y() * gy / height), 0, gy - 1);
        cells[cy * gx + cx] = true;
      }
    } else {
      vr.reason = "dropped: reprojection error far above the other views";
    }
    r.views.push_back(vr);
  }
  r.grid_coverage = static_cast<double>(std::count(cells.begin(), cells.end(), true)) / cells.size();
  const double mx = o.edge_fraction * width, my = o.edge_fraction * height;
  std::ostringstream gaps;
  if (r.corner_box.min().x() > mx) gaps << " left (nearest corner x = " << r.corner_box.min().x() << ")";
  if (r.corner_box.max().x() < width - 1 - mx)
    gaps << " right (x = " << r.corner_box.max().x() << ")";
  if (r.corner_box.min().y() > my) gaps << " top (y = " << r.corner_box.min().y() << ")";
  if (r.corner_box.max().y() < height - 1 - my)
    gaps << " bottom (y = " << r.corner_box.max().y() << ")";
  if (!gaps.str().empty()) {
    r.warnings.push_back("corners do not cover the image edges:" + gaps.str() +
                         "; distortion there is extrapolated. Add views with the board near "
                         "those borders.");
  }
  if (r.grid_coverage < 0.75) {
    std::ostringstream os;
    os << "corners cover only " << std::lround(100 * r.grid_coverage)
       << " % of an 8x6 grid over the image";
    r.warnings.push_back(os.str());
  }
  for (const std::string& wmsg : r.warnings) spdlog::warn("{}: {}", w, wmsg);
  return r;
}

IntrinsicsResult calibrateIntrinsicsFromImages(const std::string& dir, const BoardSpec& board,
                                               const IntrinsicsOptions& o) {
  const std::string w = where(o);
  board.validate(w + ": board");
  std::error_code ec;
  MUGEN_CHECK(fs::is_directory(dir, ec), w, "'" << dir << "' is not a folder of images");
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (!e.is_regular_file()) continue;
    std::string ext = e.path().extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), ::tolower);
    if (ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".bmp" || ext == ".tif" ||
        ext == ".tiff")
      files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  MUGEN_CHECK(!files.empty(), w, "no images (.png, .jpg, .bmp, .tif) in " << dir);

  std::vector<Detection> det(files.size());
  std::vector<cv::Size> sizes(files.size());
  std::vector<std::string> read_errors(files.size());
  {
    std::optional<Progress> progress;
    if (o.progress) progress.emplace("detect board " + o.camera_name, files.size());
    tbb::parallel_for(size_t{0}, files.size(), [&](size_t i) {
      const cv::Mat gray = cv::imread(files[i].string(), cv::IMREAD_GRAYSCALE);
      if (gray.empty()) {
        read_errors[i] = "cannot be read as an image";
      } else {
        sizes[i] = gray.size();
        Image img;
        img.width = gray.cols;
        img.height = gray.rows;
        img.format = PixelFormat::kMono8;
        img.data.assign(gray.datastart, gray.dataend);
        det[i] = detectBoard(img, board, o.detect);
      }
      if (progress) progress->tick();
    });
  }
  for (size_t i = 0; i < files.size(); ++i) {
    MUGEN_CHECK(read_errors[i].empty(), files[i].string(), read_errors[i]);
    MUGEN_CHECK(sizes[i] == sizes[0], w,
                files[i].filename().string()
                    << " is " << sizes[i].width << "x" << sizes[i].height << ", "
                    << files[0].filename().string() << " is " << sizes[0].width << "x"
                    << sizes[0].height << ": one camera's images must share one size");
  }
  std::vector<BoardView> views;
  std::map<DetectStatus, int> counts;
  for (size_t i = 0; i < files.size(); ++i) {
    ++counts[det[i].status];
    if (det[i].ok())
      views.push_back({files[i].filename().string(), det[i].corners});
    else
      spdlog::info("{}: {}: {}", w, files[i].filename().string(), det[i].reason);
  }
  if (static_cast<int>(views.size()) < o.min_views) {
    std::ostringstream os;
    os << "the " << board.cols << "x" << board.rows << " board was found in " << views.size()
       << " of " << files.size() << " images in " << dir << " (needs " << o.min_views << ")";
    std::string sep = ": ";
    for (const auto& [s, n] : counts) {
      if (s == DetectStatus::kFound) continue;
      os << sep << n << " " << detectStatusName(s);
      sep = ", ";
    }
    if (counts[DetectStatus::kLargerBoard] > 0)
      os << ". The board shows more squares than the spec " << board.text()
         << " says: COLSxROWS counts inner corners";
    else if (views.empty() && counts[DetectStatus::kNoBoard] == static_cast<int>(files.size()))
      os << ". No image shows a board of this size: check that COLSxROWS in " << board.text()
         << " counts the inner corners of the board in the pictures";
    throw Error(w, os.str());
  }
  IntrinsicsResult r = calibrateFromViews(views, sizes[0].width, sizes[0].height, board, o);
  // Views that were never detected keep their reason.
  std::vector<ViewResult> all;
  size_t k = 0;
  for (size_t i = 0; i < files.size(); ++i) {
    if (det[i].ok()) {
      ViewResult vr = r.views[k++];
      vr.edge_width_px = det[i].edge_width_px;
      all.push_back(vr);
    } else {
      all.push_back({files[i].filename().string(), det[i].status, det[i].reason,
                     det[i].edge_width_px, -1, false});
    }
  }
  r.views = std::move(all);
  return r;
}

nlohmann::json toJson(const IntrinsicsResult& r) {
  nlohmann::json views = nlohmann::json::array();
  for (const ViewResult& v : r.views) {
    nlohmann::json j = {{"image", v.source}, {"status", detectStatusName(v.status)}, {"used", v.used}};
    if (v.used) j["rms_px"] = v.rms_px;
    if (v.edge_width_px > 0) j["edge_width_px"] = v.edge_width_px;
    if (!v.reason.empty()) j["reason"] = v.reason;
    views.push_back(j);
  }
  // The camera's fields as rig.json writes them (core/camera_json.h), without a pose.
  nlohmann::json j = cameraToJson(r.camera);
  j.erase("cam_from_world");
  j.erase("name");
  j.erase("serial");
  j.update({{"camera", r.camera.name},
            {"rms_px", r.rms_px},
            {"used_views", r.used_views},
            {"corner_box",
             {{"min", {r.corner_box.min().x(), r.corner_box.min().y()}},
              {"max", {r.corner_box.max().x(), r.corner_box.max().y()}}}},
            {"grid_coverage", r.grid_coverage},
            {"warnings", r.warnings},
            {"views", views}});
  return j;
}

}  // namespace mugen::calib

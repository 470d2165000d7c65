#include "core/take_masks.h"

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <vector>

#include "core/error.h"
#include "core/fileio.h"
#include "core/image_cv.h"

namespace mugen {

namespace fs = std::filesystem;

std::string takeMaskPath(const std::string& take_dir, const std::string& camera,
                         uint32_t set_index) {
  char name[32];
  std::snprintf(name, sizeof name, "frame_%06u.png", set_index);
  return (fs::path(take_dir) / "masks" / camera / name).string();
}

void writeTakeMask(const std::string& take_dir, const TakeCamera& camera, uint32_t set_index,
                   const Image& mask) {
  const std::string path = takeMaskPath(take_dir, camera.name, set_index);
  const std::string where = path + ", camera " + camera.name + ", frame set " +
                            std::to_string(set_index);
  MUGEN_CHECK(mask.format == PixelFormat::kMono8 && mask.data.size() == mask.expectedSize(),
              where, "a mask must be 8-bit grey (" << pixelFormatName(mask.format) << " given)");
  MUGEN_CHECK(mask.width == camera.width && mask.height == camera.height, where,
              "mask is " << mask.width << "x" << mask.height << ", the camera " << camera.width
                         << "x" << camera.height);
  std::error_code ec;
  fs::create_directories(fs::path(path).parent_path(), ec);
  if (ec) throw Error(fs::path(path).parent_path().string(), "cannot create: " + ec.message());
  std::vector<uint8_t> copy = mask.data;
  const cv::Mat m(mask.height, mask.width, CV_8UC1, copy.data());
  std::vector<uint8_t> buf;
  MUGEN_CHECK(cv::imencode(".png", m, buf), where, "PNG encoding failed");
  writeFileAtomic(path, std::string_view(reinterpret_cast<const char*>(buf.data()), buf.size()));
}

std::optional<Image> readTakeMask(const TakeReader& take, size_t camera, uint32_t set_index) {
  MUGEN_CHECK(camera < take.cameraCount(), take.dir(), "camera index " << camera << " out of range");
  const TakeCamera& c = take.info().cameras[camera];
  if (!c.masks) return std::nullopt;
  const std::string path = takeMaskPath(take.dir(), c.name, set_index);
  const std::string where = path + ", camera " + c.name + ", frame set " +
                            std::to_string(set_index);
  MUGEN_CHECK(fs::is_regular_file(path), where,
              "mask missing (take.json says the camera has a mask for every frame set)");
  const std::vector<uint8_t> bytes = readFileBytes(path);
  const cv::Mat m = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  MUGEN_CHECK(!m.empty() && m.type() == CV_8UC1, where, "not a readable 8-bit PNG");
  MUGEN_CHECK(m.cols == c.width && m.rows == c.height, where,
              "mask is " << m.cols << "x" << m.rows << ", the camera " << c.width << "x"
                         << c.height);
  return imageFromMat(m, PixelFormat::kMono8);
}

}  // namespace mugen

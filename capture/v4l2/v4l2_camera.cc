#include "capture/v4l2/v4l2_camera.h"

#include <fcntl.h>
#include <linux/videodev2.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <vector>

#include "capture/v4l2/convert.h"
#include "core/error.h"

namespace mugen::capture {

namespace {

int xioctl(int fd, unsigned long req, void* arg) {
  int r;
  do r = ::ioctl(fd, req, arg);
  while (r < 0 && errno == EINTR);
  return r;
}

std::string fourccName(uint32_t f) {
  return std::string{char(f & 0xFF), char((f >> 8) & 0xFF), char((f >> 16) & 0xFF), char((f >> 24) & 0xFF)};
}

class V4l2Camera final : public CameraSource {
 public:
  V4l2Camera(const CameraConfig& cfg, double fps) : cfg_(cfg) {
    where_ = "camera " + cfg.name + " (" + cfg.device + ")";
    MUGEN_CHECK(cfg.pixel_format == PixelFormat::kRgb8, where_ + ": pixel_format",
                "V4L2 cameras are recorded as RGB8, got " << pixelFormatName(cfg.pixel_format));
    fd_ = ::open(cfg.device.c_str(), O_RDWR | O_NONBLOCK | O_CLOEXEC);
    if (fd_ < 0) {
      const int e = errno;
      throw Error(where_, e == ENOENT ? "no such device (is the camera plugged in?)"
                                      : std::string("cannot open: ") + std::strerror(e));
    }
    v4l2_capability cap{};
    if (xioctl(fd_, VIDIOC_QUERYCAP, &cap) < 0) {
      const int e = errno;
      ::close(fd_);
      fd_ = -1;
      throw Error(where_, std::string("not a V4L2 device: ") + std::strerror(e));
    }
    const uint32_t caps = (cap.capabilities & V4L2_CAP_DEVICE_CAPS) ? cap.device_caps : cap.capabilities;
    if (!(caps & V4L2_CAP_VIDEO_CAPTURE) || !(caps & V4L2_CAP_STREAMING)) {
      ::close(fd_);
      fd_ = -1;
      throw Error(where_, "device cannot capture video by streaming");
    }
    negotiate(fps);
  }
  ~V4l2Camera() override {
    stop();
    if (fd_ >= 0) ::close(fd_);
  }

  const std::string& name() const override { return cfg_.name; }
  std::string serial() const override { return cfg_.device; }
  int width() const override { return width_; }
  int height() const override { return height_; }
  PixelFormat format() const override { return PixelFormat::kRgb8; }

  void start() override {
    if (streaming_) return;
    v4l2_requestbuffers req{};
    req.count = static_cast<uint32_t>(cfg_.buffers);
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    MUGEN_CHECK(xioctl(fd_, VIDIOC_REQBUFS, &req) == 0 && req.count >= 2, where_,
                "cannot get mmap buffers: " << std::strerror(errno));
    for (uint32_t i = 0; i < req.count; ++i) {
      v4l2_buffer b{};
      b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
      b.memory = V4L2_MEMORY_MMAP;
      b.index = i;
      MUGEN_CHECK(xioctl(fd_, VIDIOC_QUERYBUF, &b) == 0, where_, "VIDIOC_QUERYBUF: " << std::strerror(errno));
      void* p = ::mmap(nullptr, b.length, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, b.m.offset);
      MUGEN_CHECK(p != MAP_FAILED, where_, "mmap: " << std::strerror(errno));
      maps_.push_back({p, b.length});
      MUGEN_CHECK(xioctl(fd_, VIDIOC_QBUF, &b) == 0, where_, "VIDIOC_QBUF: " << std::strerror(errno));
    }
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    MUGEN_CHECK(xioctl(fd_, VIDIOC_STREAMON, &type) == 0, where_, "VIDIOC_STREAMON: " << std::strerror(errno));
    streaming_ = true;
  }

  void stop() override {
    if (!streaming_) return;
    int type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    xioctl(fd_, VIDIOC_STREAMOFF, &type);
    for (auto& m : maps_) ::munmap(m.first, m.second);
    maps_.clear();
    v4l2_requestbuffers req{};
    req.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    req.memory = V4L2_MEMORY_MMAP;
    xioctl(fd_, VIDIOC_REQBUFS, &req);
    streaming_ = false;
  }

  std::optional<CameraFrame> grab(double timeout_s) override {
    MUGEN_CHECK(streaming_, where_, "grab() before start()");
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(timeout_s * 1000));
    if (r == 0) return std::nullopt;
    MUGEN_CHECK(r > 0 && !(p.revents & (POLLERR | POLLHUP)), where_, "the camera disconnected");
    v4l2_buffer b{};
    b.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    b.memory = V4L2_MEMORY_MMAP;
    if (xioctl(fd_, VIDIOC_DQBUF, &b) < 0) {
      if (errno == EAGAIN) return std::nullopt;
      throw Error(where_, std::string("VIDIOC_DQBUF: ") + std::strerror(errno));
    }
    CameraFrame f;
    f.host_time_s = v4l2::hostTime(b.flags, b.timestamp.tv_sec, b.timestamp.tv_usec, steadySeconds());
    f.frame_id = b.sequence;
    f.device_time_s = b.timestamp.tv_sec + b.timestamp.tv_usec * 1e-6;
    const bool bad = b.flags & V4L2_BUF_FLAG_ERROR;
    std::optional<CameraFrame> out;
    if (!bad) {
      try {
        f.image = v4l2::toRgb(wire_, static_cast<const uint8_t*>(maps_[b.index].first), b.bytesused,
                              width_, height_, where_ + ", frame " + std::to_string(b.sequence));
        out = std::move(f);
        ++stats_.frames;
      } catch (const Error&) {
        ++stats_.failures;  // a corrupt frame from the camera is a lost frame, not a crash
      }
    } else {
      ++stats_.failures;
    }
    xioctl(fd_, VIDIOC_QBUF, &b);
    return out;
  }

  CameraStats stats() override { return stats_; }

 private:
  void negotiate(double fps) {
    const uint32_t want = cfg_.v4l2_format == "MJPEG" ? V4L2_PIX_FMT_MJPEG : V4L2_PIX_FMT_YUYV;
    v4l2_format f{};
    f.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    MUGEN_CHECK(xioctl(fd_, VIDIOC_G_FMT, &f) == 0, where_, "VIDIOC_G_FMT: " << std::strerror(errno));
    if (cfg_.width > 0) f.fmt.pix.width = static_cast<uint32_t>(cfg_.width);
    if (cfg_.height > 0) f.fmt.pix.height = static_cast<uint32_t>(cfg_.height);
    f.fmt.pix.pixelformat = want;
    f.fmt.pix.field = V4L2_FIELD_NONE;
    MUGEN_CHECK(xioctl(fd_, VIDIOC_S_FMT, &f) == 0, where_, "VIDIOC_S_FMT: " << std::strerror(errno));
    MUGEN_CHECK(f.fmt.pix.pixelformat == want, where_,
                "asked for " << cfg_.v4l2_format << ", the driver offers " << fourccName(f.fmt.pix.pixelformat));
    width_ = static_cast<int>(f.fmt.pix.width);
    height_ = static_cast<int>(f.fmt.pix.height);
    MUGEN_CHECK((cfg_.width == 0 || width_ == cfg_.width) && (cfg_.height == 0 || height_ == cfg_.height),
                where_, "asked for " << cfg_.width << "x" << cfg_.height << ", the driver chose " << width_ << "x" << height_);
    wire_ = want == V4L2_PIX_FMT_MJPEG ? v4l2::WireFormat::kMjpeg : v4l2::WireFormat::kYuyv;
    v4l2_streamparm parm{};
    parm.type = V4L2_BUF_TYPE_VIDEO_CAPTURE;
    parm.parm.capture.timeperframe.numerator = 1000;
    parm.parm.capture.timeperframe.denominator = static_cast<uint32_t>(std::lround(fps * 1000));
    xioctl(fd_, VIDIOC_S_PARM, &parm);  // not every camera can set its rate; it is measured anyway
  }

  CameraConfig cfg_;
  std::string where_;
  int fd_ = -1;
  int width_ = 0, height_ = 0;
  v4l2::WireFormat wire_ = v4l2::WireFormat::kYuyv;
  bool streaming_ = false;
  std::vector<std::pair<void*, size_t>> maps_;
  CameraStats stats_;
};

}  // namespace

std::unique_ptr<CameraSource> openV4l2Camera(const CameraConfig& config, double fps) {
  return std::make_unique<V4l2Camera>(config, fps);
}

}  // namespace mugen::capture

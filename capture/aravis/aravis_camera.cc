#include "capture/aravis/aravis_camera.h"

#include <arpa/inet.h>
#include <arv.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <mutex>

#include "capture/aravis/aravis_system.h"
#include "capture/aravis/test_pattern.h"
#include "capture/camera/thread_priority.h"
#include "core/error.h"

namespace mugen::capture {

namespace {

std::string takeError(GError** err) {
  if (!*err) return "";
  std::string m = (*err)->message ? (*err)->message : "unknown Aravis error";
  g_clear_error(err);
  return m;
}

// The host address on the same IPv4 subnet as `device`, so the camera streams back to us.
std::string interfaceFor(const std::string& device, const std::string& where) {
  in_addr dev{};
  MUGEN_CHECK(inet_pton(AF_INET, device.c_str(), &dev) == 1, where,
              "\"" << device << "\" is not an IPv4 address");
  if ((ntohl(dev.s_addr) >> 24) == 127) return "127.0.0.1";
  ifaddrs* list = nullptr;
  MUGEN_CHECK(getifaddrs(&list) == 0, where, "cannot list network interfaces: " << std::strerror(errno));
  std::string found;
  for (ifaddrs* i = list; i && found.empty(); i = i->ifa_next) {
    if (!i->ifa_addr || !i->ifa_netmask || i->ifa_addr->sa_family != AF_INET) continue;
    const auto a = reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr.s_addr;
    const auto m = reinterpret_cast<sockaddr_in*>(i->ifa_netmask)->sin_addr.s_addr;
    if ((a & m) == (dev.s_addr & m)) {
      char buf[INET_ADDRSTRLEN];
      inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(i->ifa_addr)->sin_addr, buf, sizeof buf);
      found = buf;
    }
  }
  freeifaddrs(list);
  MUGEN_CHECK(!found.empty(), where,
              "no network interface is on the subnet of " << device
                                                          << "; set \"interface_address\"");
  return found;
}

class AravisCamera final : public CameraSource {
 public:
  AravisCamera(const CameraConfig& cfg, double fps, uint32_t index) : cfg_(cfg), fps_(fps) {
    serial_ = !cfg.address.empty() ? cfg.address : !cfg.serial.empty() ? cfg.serial : cfg.device_id;
    where_ = "camera " + cfg.name + " (" + serial_ + ")";
    try {
      open();
      configure();
      if (cfg.test_stamp) stampFake(index);
    } catch (...) {
      // A constructor that throws gets no destructor: without this the control-lost handler
      // would stay connected to a freed object and Aravis's heartbeat thread would write into
      // it (a reconnect that fails half-way, e.g. while the camera reboots).
      release();
      throw;
    }
  }

  void stampFake(uint32_t index) {
    const CameraConfig& cfg = cfg_;
    {
      ArvDevice* dev = arv_camera_get_device(camera_);
      MUGEN_CHECK(ARV_IS_FAKE_DEVICE(dev), where_ + ": test_stamp",
                  "stamping is only possible on an in-process fake camera (device_id \"Fake_1\")");
      MUGEN_CHECK(cfg.trigger == Trigger::kFreeRun, where_ + ": trigger",
                  "Aravis's in-process Fake stream ignores triggers; use \"trigger\": \"free\"");
      ArvFakeCamera* fake = arv_fake_device_get_fake_camera(ARV_FAKE_DEVICE(dev));
      aravis::installStampPattern(fake, index);
      // Every in-process fake camera ticks on multiples of its period in absolute time, so fake
      // cameras of one studio expose together, as if sharing a trigger line.
      arv_fake_camera_set_trigger_frequency(fake, fps_);
    }
  }

  ~AravisCamera() override {
    try {
      stop();
    } catch (...) {
    }
    release();
  }

  void release() {
    if (!camera_) return;
    if (lost_handler_) g_signal_handler_disconnect(arv_camera_get_device(camera_), lost_handler_);
    lost_handler_ = 0;
    g_object_unref(camera_);
    camera_ = nullptr;
  }

  const std::string& name() const override { return cfg_.name; }
  std::string serial() const override { return serial_; }
  int width() const override { return width_; }
  int height() const override { return height_; }
  PixelFormat format() const override { return cfg_.pixel_format; }
  bool softwareTriggered() const override { return cfg_.trigger == Trigger::kSoftware; }

  void start() override {
    if (stream_) return;
    GError* err = nullptr;
    const bool gv = arv_camera_is_gv_device(camera_);
    if (gv)
      arv_gv_device_set_stream_options(ARV_GV_DEVICE(arv_camera_get_device(camera_)),
                                       cfg_.packet_socket ? ARV_GV_STREAM_OPTION_NONE
                                                          : ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
    stream_ = arv_camera_create_stream(camera_, &AravisCamera::streamEvent, this, &err);
    MUGEN_CHECK(stream_, where_, "cannot create the stream: " << takeError(&err));
    const guint payload = arv_camera_get_payload(camera_, &err);
    MUGEN_CHECK(!err, where_, "cannot read the payload size: " << takeError(&err));
    MUGEN_CHECK(payload >= frameBytes(), where_,
                "payload " << payload << " bytes is smaller than the image (" << frameBytes() << ")");
    if (gv && ARV_IS_GV_STREAM(stream_)) {
      // Without the packet socket (root or CAP_NET_RAW gives Aravis a 32 MB ring), frames wait
      // in the UDP socket while the receive thread is descheduled; Aravis's automatic size is one
      // payload, which with the kernel's per-packet overhead does not even hold one frame. The
      // kernel caps this at net.core.rmem_max (docs/capture.md).
      const guint64 want = cfg_.socket_buffer_bytes > 0 ? static_cast<guint64>(cfg_.socket_buffer_bytes)
                                                        : std::min<guint64>(8ull * payload, 64ull << 20);
      g_object_set(stream_, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED, "socket-buffer-size",
                   static_cast<gint>(want), nullptr);
    }
    for (int i = 0; i < cfg_.buffers; ++i) arv_stream_push_buffer(stream_, arv_buffer_new_allocate(payload));
    arv_camera_start_acquisition(camera_, &err);
    MUGEN_CHECK(!err, where_, "cannot start acquisition: " << takeError(&err));
  }

  void stop() override {
    if (!stream_) return;
    GError* err = nullptr;
    arv_camera_stop_acquisition(camera_, &err);
    g_clear_error(&err);
    collectStats();
    g_object_unref(stream_);
    stream_ = nullptr;
  }

  std::optional<CameraFrame> grab(double timeout_s) override {
    MUGEN_CHECK(stream_, where_, "grab() before start()");
    const double deadline = steadySeconds() + timeout_s;
    for (;;) {
      MUGEN_CHECK(!lost_.load(), where_, "the camera disconnected (control lost)");
      const double left = deadline - steadySeconds();
      if (left <= 0) return std::nullopt;
      ArvBuffer* buf = arv_stream_timeout_pop_buffer(stream_, static_cast<guint64>(left * 1e6));
      if (!buf) return std::nullopt;
      if (arv_buffer_get_status(buf) != ARV_BUFFER_STATUS_SUCCESS) {
        arv_stream_push_buffer(stream_, buf);
        continue;  // counted by the stream's own statistics
      }
      CameraFrame f;
      // When the stream thread received the buffer (realtime clock), moved onto the steady
      // clock: the time this thread got to it would carry our own scheduling delays. The clock
      // pair is read in a tight bracket (see ClockPair): a preemption between two plain reads
      // made the smallest-offset filter below shift this camera a frame set early for good.
      const ClockPair clocks = readClockPair();
      const guint64 sys_ns = arv_buffer_get_system_timestamp(buf);
      const double received = sys_ns ? clocks.toSteady(static_cast<double>(sys_ns) * 1e-9) : clocks.steady_s;
      f.host_time_s = received;
      const guint64 dev_ns = arv_buffer_get_timestamp(buf);
      if (dev_ns) {
        // The device's own timestamp, mapped onto the host clock by the smallest offset seen
        // (a frame that came through fastest), is free of the host's receive jitter. The
        // offset may creep up 60 us/s so clock drift cannot pin it.
        const double dev = static_cast<double>(dev_ns) * 1e-9;
        const double o = received - dev;
        clock_offset_ = have_offset_ ? std::min(clock_offset_ + 2e-6, o) : o;
        have_offset_ = true;
        f.host_time_s = dev + clock_offset_;
      }
      f.frame_id = arv_buffer_get_frame_id(buf);
      f.device_time_s = static_cast<double>(arv_buffer_get_timestamp(buf)) * 1e-9;
      f.image.width = width_;
      f.image.height = height_;
      f.image.format = cfg_.pixel_format;
      size_t size = 0;
      const auto* p = static_cast<const uint8_t*>(arv_buffer_get_data(buf, &size));
      const int bw = arv_buffer_get_image_width(buf), bh = arv_buffer_get_image_height(buf);
      if (!p || bw != width_ || bh != height_) {
        arv_stream_push_buffer(stream_, buf);
        throw Error(where_, "delivered a " + std::to_string(bw) + "x" + std::to_string(bh) +
                                " buffer, configured " + std::to_string(width_) + "x" +
                                std::to_string(height_));
      }
      // The size reported with the data can be 0 (fake cameras with a fill callback); the
      // configured region is authoritative.
      f.image.data.assign(p, p + frameBytes());
      arv_stream_push_buffer(stream_, buf);
      ++delivered_;
      return f;
    }
  }

  void softwareTrigger() override {
    GError* err = nullptr;
    arv_camera_software_trigger(camera_, &err);
    MUGEN_CHECK(!err, where_, "software trigger failed: " << takeError(&err));
  }

  // Runs on Aravis's receive thread.
  static void streamEvent(void* self, ArvStreamCallbackType type, ArvBuffer*) {
    auto* cam = static_cast<AravisCamera*>(self);
    if (type != ARV_STREAM_CALLBACK_TYPE_INIT) return;
    nameThisThread("rx-" + cam->cfg_.name);
    if (cam->cfg_.realtime) cam->rx_priority_ = raiseThisThread(20);
  }

  CameraStats stats() override {
    collectStats();
    std::lock_guard<std::mutex> lock(stats_mutex_);
    CameraStats s = stats_;
    s.frames = delivered_;
    GError* err = nullptr;
    if (arv_camera_is_feature_available(camera_, "DeviceTemperature", &err) && !err) {
      const double t = arv_camera_get_float(camera_, "DeviceTemperature", &err);
      if (!err && std::isfinite(t)) s.temperature_c = t;
    }
    g_clear_error(&err);
    return s;
  }

 private:
  size_t frameBytes() const {
    return static_cast<size_t>(width_) * height_ * bytesPerPixel(cfg_.pixel_format);
  }

  void open() {
    GError* err = nullptr;
    if (!cfg_.address.empty()) {
      const std::string iface =
          cfg_.interface_address.empty() ? interfaceFor(cfg_.address, where_) : cfg_.interface_address;
      GInetAddress* dev = g_inet_address_new_from_string(cfg_.address.c_str());
      GInetAddress* host = g_inet_address_new_from_string(iface.c_str());
      if (!dev || !host) {
        if (dev) g_object_unref(dev);
        if (host) g_object_unref(host);
        throw Error(where_, "invalid address \"" + cfg_.address + "\" or interface \"" + iface + "\"");
      }
      ArvDevice* device = arv_gv_device_new(host, dev, &err);
      g_object_unref(dev);
      g_object_unref(host);
      MUGEN_CHECK(device, where_, "no GigE Vision camera answers at " << cfg_.address << " (via "
                                                                      << iface << "): " << takeError(&err));
      camera_ = arv_camera_new_with_device(device, &err);
      g_object_unref(device);
    } else if (!cfg_.serial.empty()) {
      std::string id;
      for (const auto& d : aravis::discover())
        if (d.serial == cfg_.serial) id = d.id;
      MUGEN_CHECK(!id.empty(), where_, "no camera with serial " << cfg_.serial << " was discovered");
      camera_ = arv_camera_new(id.c_str(), &err);
    } else {
      camera_ = arv_camera_new(cfg_.device_id.c_str(), &err);
    }
    MUGEN_CHECK(camera_, where_, "cannot open: " << takeError(&err));
    lost_handler_ = g_signal_connect(arv_camera_get_device(camera_), "control-lost",
                                     G_CALLBACK(+[](ArvDevice*, gpointer self) {
                                       static_cast<AravisCamera*>(self)->lost_.store(true);
                                     }),
                                     this);
  }

  void check(GError** err, const char* what) {
    if (*err) throw Error(where_, std::string("cannot set ") + what + ": " + takeError(err));
  }

  void configure() {
    GError* err = nullptr;
    // A previous client may have left acquisition running.
    arv_camera_stop_acquisition(camera_, &err);
    g_clear_error(&err);
    arv_camera_set_acquisition_mode(camera_, ARV_ACQUISITION_MODE_CONTINUOUS, &err);
    check(&err, "AcquisitionMode");
    arv_camera_set_pixel_format_from_string(camera_, pixelFormatName(cfg_.pixel_format), &err);
    check(&err, "PixelFormat");
    int w = cfg_.width, h = cfg_.height;
    if (w == 0 || h == 0) {
      int sw = 0, sh = 0;
      arv_camera_get_sensor_size(camera_, &sw, &sh, &err);
      check(&err, "region (reading the sensor size)");
      if (w == 0) w = sw - cfg_.offset_x;
      if (h == 0) h = sh - cfg_.offset_y;
    }
    arv_camera_set_region(camera_, cfg_.offset_x, cfg_.offset_y, w, h, &err);
    check(&err, "region");
    int x = 0, y = 0;
    arv_camera_get_region(camera_, &x, &y, &width_, &height_, &err);
    check(&err, "region (read back)");
    MUGEN_CHECK(width_ == w && height_ == h && x == cfg_.offset_x && y == cfg_.offset_y, where_,
                "asked for region " << w << "x" << h << "+" << cfg_.offset_x << "+" << cfg_.offset_y
                                    << ", the camera set " << width_ << "x" << height_ << "+" << x << "+" << y);
    if (cfg_.exposure_us > 0) {
      arv_camera_set_exposure_time(camera_, cfg_.exposure_us, &err);
      check(&err, "ExposureTime");
    }
    if (cfg_.gain_db >= 0) {
      arv_camera_set_gain(camera_, cfg_.gain_db, &err);
      check(&err, "Gain");
    }
    // Setting the frame rate turns triggering off on many cameras, so it comes first.
    if (arv_camera_is_frame_rate_available(camera_, &err) && !err) {
      arv_camera_set_frame_rate(camera_, fps_, &err);
      check(&err, "AcquisitionFrameRate");
    }
    g_clear_error(&err);
    switch (cfg_.trigger) {
      case Trigger::kFreeRun:
        arv_camera_clear_triggers(camera_, &err);
        check(&err, "TriggerMode Off");
        break;
      case Trigger::kSoftware:
        arv_camera_set_trigger(camera_, "Software", &err);
        check(&err, "TriggerSource Software");
        break;
      case Trigger::kLine:
        arv_camera_set_trigger(camera_, cfg_.trigger_line.c_str(), &err);
        check(&err, "TriggerSource");
        break;
    }
    if (arv_camera_is_gv_device(camera_)) {
      if (cfg_.packet_size > 0)
        arv_camera_gv_set_packet_size(camera_, cfg_.packet_size, &err);
      else
        arv_camera_gv_auto_packet_size(camera_, &err);
      check(&err, "GevSCPSPacketSize");
    }
  }

  void collectStats() {
    if (!stream_) return;
    guint64 completed = 0, failures = 0, underruns = 0;
    arv_stream_get_statistics(stream_, &completed, &failures, &underruns);
    guint64 resent = 0, missing = 0;
    if (ARV_IS_GV_STREAM(stream_)) arv_gv_stream_get_statistics(ARV_GV_STREAM(stream_), &resent, &missing);
    std::lock_guard<std::mutex> lock(stats_mutex_);
    stats_.failures = failures;
    stats_.underruns = underruns;
    stats_.resent_packets = resent;
    stats_.missing_packets = missing;
  }

  CameraConfig cfg_;
  double fps_;
  std::string serial_, where_;
  ArvCamera* camera_ = nullptr;
  ArvStream* stream_ = nullptr;
  gulong lost_handler_ = 0;
  std::atomic<bool> lost_{false};
  std::string rx_priority_ = "normal";
  int width_ = 0, height_ = 0;
  bool have_offset_ = false;
  double clock_offset_ = 0;
  std::atomic<uint64_t> delivered_{0};
  std::mutex stats_mutex_;
  CameraStats stats_;
};

}  // namespace

std::unique_ptr<CameraSource> openAravisCamera(const CameraConfig& config, double fps,
                                               uint32_t camera_index) {
  // Opening builds the camera's GenICam document and starts Aravis's threads; cameras that
  // reconnect from their own grab threads at the same time corrupted Aravis's DOM objects here,
  // so one camera opens at a time.
  static std::mutex open_mutex;
  std::lock_guard<std::mutex> lock(open_mutex);
  return std::make_unique<AravisCamera>(config, fps, camera_index);
}

}  // namespace mugen::capture

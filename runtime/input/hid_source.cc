#include "runtime/input/hid_source.h"

#include <hidapi.h>
#include <iterator>
#include <libusb.h>
#include <spdlog/spdlog.h>

#include "runtime/input/hydra/hydra.h"
#include "runtime/input/pen/pen.h"

namespace mugen::runtime::input {

namespace {

constexpr size_t kMaxReport = 256;

bool matches(const std::vector<UsbId>& ids, uint16_t vid, uint16_t pid) {
  for (const UsbId& id : ids)
    if (id.vendor == vid && (id.product == 0 || id.product == pid)) return true;
  return false;
}

// hid_init once per process; hidapi keeps no per-call state we could leak.
bool hidReady() {
  static const bool ok = hid_init() == 0;
  return ok;
}

}  // namespace

const char* connectionStateName(ConnectionState s) {
  constexpr const char* kNames[] = {"searching", "connected", "lost"};  // in ConnectionState's order
  const auto i = static_cast<size_t>(s);
  return i < std::size(kNames) ? kNames[i] : "?";
}

HidSource::HidSource(const InputConfig& config) : config_(config), ids_(knownIds(config.device)) {
  ids_.insert(ids_.end(), config.extra_ids.begin(), config.extra_ids.end());
}

HidSource::~HidSource() { close(); }

void HidSource::close() {
  if (dev_) hid_close(static_cast<hid_device*>(dev_));
  dev_ = nullptr;
}

bool HidSource::tryOpen() {
  if (!hidReady()) return false;
  hid_device_info* list = hid_enumerate(0, 0);
  std::string data_path, command_path;
  for (hid_device_info* d = list; d; d = d->next) {
    if (!matches(ids_, d->vendor_id, d->product_id)) continue;
    if (config_.device == DeviceKind::kHydra) {
      if (d->interface_number == hydra::kDataInterface) data_path = d->path;
      if (d->interface_number == hydra::kCommandInterface) command_path = d->path;
    } else if (config_.device == DeviceKind::kPen) {
      // A tablet exposes several collections; the pen is the digitizer page's Pen usage
      // (hidraw reports usage 0 where it cannot tell: take the first then).
      if (data_path.empty() || (d->usage_page == pen::kUsagePageDigitizer && d->usage == pen::kUsagePen))
        data_path = d->path;
    } else if (data_path.empty()) {
      data_path = d->path;
    }
  }
  hid_free_enumeration(list);
  if (data_path.empty()) return false;
  hid_device* dev = hid_open_path(data_path.c_str());
  if (!dev) {
    spdlog::warn("input: found a {} at {} but cannot open it (permissions? see config/99-mugen-input.rules)",
                 deviceKindName(config_.device), data_path);
    return false;
  }
  hid_set_nonblocking(dev, 1);
  dev_ = dev;
  path_ = data_path;
  if (config_.device == DeviceKind::kHydra) sendHydraMotionMode(command_path);
  return true;
}

void HidSource::sendHydraMotionMode(const std::string& command_path) {
  const std::vector<uint8_t> feature = hydra::motionModeFeatureReport();
  if (!command_path.empty()) {
    if (hid_device* cmd = hid_open_path(command_path.c_str())) {
      const int n = hid_send_feature_report(cmd, feature.data(), feature.size());
      hid_close(cmd);
      if (n >= 0) return;
    }
  }
  // Fall-back: SET_REPORT (feature, id 0) on the command interface through libusb.
  libusb_context* ctx = nullptr;
  if (libusb_init(&ctx) != 0) {
    spdlog::warn("input: hydra: cannot send the motion-mode feature report (hidapi and libusb failed)");
    return;
  }
  libusb_device_handle* h = libusb_open_device_with_vid_pid(ctx, hydra::kVendorId, hydra::kProductId);
  int rc = -1;
  if (h) {
    // The three fields are different enums: combined as bytes (C++20 deprecates enum | enum).
    constexpr uint8_t kRequestType = uint8_t(LIBUSB_ENDPOINT_OUT) | uint8_t(LIBUSB_REQUEST_TYPE_CLASS) |
                                     uint8_t(LIBUSB_RECIPIENT_INTERFACE);
    rc = libusb_control_transfer(h, kRequestType,
                                 0x09 /* SET_REPORT */, 0x0300 /* feature, report id 0 */,
                                 hydra::kCommandInterface, const_cast<uint8_t*>(feature.data() + 1),
                                 static_cast<uint16_t>(feature.size() - 1), 1000);
    libusb_close(h);
  }
  libusb_exit(ctx);
  if (rc < 0) spdlog::warn("input: hydra: the motion-mode feature report failed; it stays in gamepad mode");
}

void HidSource::poll(double now_s, std::vector<TimedReport>& out) {
  if (state_ != ConnectionState::kConnected) {
    if (now_s < next_attempt_s_) return;
    next_attempt_s_ = now_s + config_.reconnect_interval_s;
    if (!tryOpen()) return;
    state_ = ConnectionState::kConnected;
    ++connects_;
    spdlog::info("input: {} connected ({})", deviceKindName(config_.device), path_);
  }
  uint8_t buf[kMaxReport];
  // Bounded: a device flooding reports cannot stall the display frame.
  for (int i = 0; i < 64; ++i) {
    const int n = hid_read(static_cast<hid_device*>(dev_), buf, sizeof buf);
    if (n == 0) return;
    if (n < 0) {
      spdlog::error("input: {} vanished ({}); retrying every {} s", deviceKindName(config_.device), path_,
                    config_.reconnect_interval_s);
      close();
      state_ = ConnectionState::kLost;
      ++losses_;
      next_attempt_s_ = now_s + config_.reconnect_interval_s;
      return;
    }
    out.push_back({now_s, std::vector<uint8_t>(buf, buf + n)});
  }
}

}  // namespace mugen::runtime::input

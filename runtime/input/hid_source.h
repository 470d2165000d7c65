// A live HID device through hidapi (hidraw back end), found by vendor/product id and reopened
// when it comes back. Connection handling is an explicit state machine:
//
//   kSearching --found--> kConnected --read error--> kLost --interval--> kSearching ...
//
// (enumeration is retried every reconnect interval while searching). The Hydra additionally
// needs its feature report on connect; where hidapi cannot send it (some kernels refuse feature
// reports on the command interface) it goes through libusb as a control transfer.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "runtime/input/input_config.h"
#include "runtime/input/report_source.h"

namespace mugen::runtime::input {

enum class ConnectionState { kSearching, kConnected, kLost };
const char* connectionStateName(ConnectionState s);

class HidSource : public ReportSource {
 public:
  explicit HidSource(const InputConfig& config);
  ~HidSource() override;
  HidSource(const HidSource&) = delete;
  HidSource& operator=(const HidSource&) = delete;

  DeviceKind device() const override { return config_.device; }
  void poll(double now_s, std::vector<TimedReport>& out) override;
  std::string status() const override { return connectionStateName(state_); }
  ConnectionState state() const { return state_; }
  size_t connects() const { return connects_; }
  size_t losses() const { return losses_; }

 private:
  bool tryOpen();
  void sendHydraMotionMode(const std::string& command_path);
  void close();

  InputConfig config_;
  std::vector<UsbId> ids_;
  ConnectionState state_ = ConnectionState::kSearching;
  void* dev_ = nullptr;  // hid_device*
  double next_attempt_s_ = -1e300;
  size_t connects_ = 0, losses_ = 0;
  std::string path_;
};

}  // namespace mugen::runtime::input

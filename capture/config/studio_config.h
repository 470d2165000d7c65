// The studio config (JSON; examples in config/): which cameras the daemon owns, how they are
// found (serial, address or device path), how they stream, how frames become sets, where takes go.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/image.h"

namespace mugen::capture {

enum class Trigger { kFreeRun, kSoftware, kLine };
enum class SyncMode { kSoftware, kHardware };

struct CameraConfig {
  std::string name;           // rig camera name
  std::string backend;        // "aravis" or "v4l2"
  // Aravis: exactly one of serial (found by discovery), address (IPv4, no discovery) or
  // device_id (an Aravis device id, e.g. "Fake_1"). V4L2: device (e.g. /dev/video0).
  std::string serial, address, device_id, device;
  std::string interface_address;  // host address that reaches `address`; found when empty
  PixelFormat pixel_format = PixelFormat::kMono8;
  std::string v4l2_format = "YUYV";  // V4L2 wire format: "YUYV" or "MJPEG"
  int width = 0, height = 0, offset_x = 0, offset_y = 0;  // 0x0: the sensor's full size
  double exposure_us = 0;  // 0: leave as is
  double gain_db = -1;     // <0: leave as is
  int packet_size = 0;     // GigE packet size in bytes; 0: negotiate
  Trigger trigger = Trigger::kSoftware;
  std::string trigger_line = "Line1";  // for Trigger::kLine
  int buffers = 16;                    // stream buffer pool
  int socket_buffer_bytes = 0;         // GigE UDP receive buffer; 0: 8 payloads, at most 64 MB
  bool packet_socket = true;           // GigE: Aravis's packet-socket ring where permitted
  bool realtime = true;                // the studio's "realtime", for the receive thread
  bool test_stamp = false;             // Aravis fake devices: stamp camera id + frame number
};

struct StudioConfig {
  std::string path;  // where it was loaded from (relative paths resolve against its folder)
  std::string name;
  std::string rig;        // rig.json; empty: an uncalibrated rig is written into takes
  std::string takes_dir;  // where `start --take NAME` puts takes
  std::string socket = "/run/mugen/capture.sock";
  // Group the control socket is given (mode 0660): its members may start and stop takes.
  // Empty: the daemon's own group.
  std::string socket_group;
  double fps = 30;
  SyncMode sync = SyncMode::kSoftware;
  double tolerance_s = 0;  // software sync: 0 means 0.7 frame periods
  bool discovery = true;   // Aravis broadcast discovery (off: cameras named by address)
  std::vector<std::string> interfaces;  // Aravis interfaces to enable ("GigEVision", "Fake", ...)
  double reconnect_interval_s = 2;
  double fsync_interval_s = 0.5;
  // Receive, grab and trigger threads at SCHED_FIFO (else nice -10) where permitted.
  bool realtime = true;
  // Frame compression in takes (core/take_codec.h names; "raw" turns it off), its worker
  // threads (0: one per processor) and how long a frame set may wait for them before its
  // remaining frames are written raw (the raw fallback).
  std::string codec = "zstd+left";
  int codec_threads = 0;
  double codec_patience_s = 0.25;
  std::vector<CameraConfig> cameras;

  // How late after its set's nominal time (plus learned latency) a frame may come.
  double tolerance() const { return tolerance_s > 0 ? tolerance_s : 0.7 / fps; }
  static StudioConfig load(const std::string& path);  // throws mugen::Error (file, field, why)
  static StudioConfig parse(const std::string& json_text, const std::string& path);
};

}  // namespace mugen::capture

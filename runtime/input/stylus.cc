#include "runtime/input/stylus.h"

#include "runtime/input/glove/glove.h"
#include "runtime/input/hydra/hydra.h"
#include "runtime/input/pen/pen.h"
#include "runtime/input/spacemouse/spacemouse.h"

namespace mugen::runtime::input {

Stylus::Stylus(const InputConfig& config) : config_(config) {}

bool Stylus::feed(const TimedReport& r) {
  const uint8_t* d = r.bytes.data();
  const size_t n = r.bytes.size();
  bool ok = false;
  switch (config_.device) {
    case DeviceKind::kHydra:
      if (auto h = hydra::parse(d, n)) {
        const hydra::Controller& c = h->controllers[config_.hydra_controller];
        const Eigen::Vector3d tip_device = c.position_mm * 1e-3 + c.orientation * config_.tip_offset;
        tip_world_ = config_.world_from_device * tip_device;
        ok = true;
      }
      break;
    case DeviceKind::kSpaceMouse:
      if (auto s = spacemouse::parse(d, n)) {
        // Relative device: each translation report moves the cursor one report period.
        if (s->translation)
          cursor_device_ += *s->translation * config_.spacemouse_speed_mps / config_.spacemouse_report_hz;
        tip_world_ = config_.world_from_device * (cursor_device_ + config_.tip_offset);
        ok = true;
      }
      break;
    case DeviceKind::kPen:
      if (auto p = pen::parse(d, n, config_.pen_layout)) {
        if (p->in_range || p->tip) {
          const Eigen::Vector3d on_tablet(p->x * config_.pen_area_m.x(), p->y * config_.pen_area_m.y(), 0);
          tip_world_ = config_.world_from_device * (on_tablet + config_.tip_offset);
        } else {
          tip_world_.reset();
        }
        ok = true;
      }
      break;
    case DeviceKind::kGlove:
      if (auto g = glove::parse(d, n, config_.glove_calibration)) {
        fingers_ = g->flexion;
        ok = true;
      }
      break;
  }
  if (ok) {
    ++accepted_;
    last_t_ = r.t_s;
  } else {
    ++rejected_;
  }
  return ok;
}

}  // namespace mugen::runtime::input

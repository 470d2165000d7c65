#include "runtime/input/scripted_path.h"

#include <cmath>

#include "core/error.h"
#include "runtime/input/hydra/hydra.h"

namespace mugen::runtime::input {

Recording hydraPath(const std::vector<PathKey>& keys, const InputConfig& config, double rate_hz) {
  MUGEN_CHECK(!keys.empty(), "stylus path", "needs at least one key");
  MUGEN_CHECK(rate_hz > 0 && rate_hz <= 10000, "stylus path", "report rate " << rate_hz << " Hz is out of range");
  for (size_t i = 1; i < keys.size(); ++i)
    MUGEN_CHECK(keys[i].t_s >= keys[i - 1].t_s, "stylus path", "key " << i << " is earlier than key " << i - 1);
  Recording rec;
  rec.device = DeviceKind::kHydra;
  const Eigen::Isometry3d device_from_world = config.world_from_device.inverse();
  const size_t n = static_cast<size_t>(std::floor((keys.back().t_s - keys.front().t_s) * rate_hz)) + 1;
  size_t k = 0;
  for (size_t i = 0; i < n; ++i) {
    const double t = keys.front().t_s + i / rate_hz;
    while (k + 1 < keys.size() && keys[k + 1].t_s <= t) ++k;
    Eigen::Vector3d tip = keys[k].tip_world;
    if (k + 1 < keys.size()) {
      const double span = keys[k + 1].t_s - keys[k].t_s;
      const double a = span > 0 ? (t - keys[k].t_s) / span : 1.0;
      tip = (1 - a) * keys[k].tip_world + a * keys[k + 1].tip_world;
    }
    // The controller held level: its centre is the tip less the offset.
    const Eigen::Vector3d centre_mm = (device_from_world * tip - config.tip_offset) * 1000.0;
    MUGEN_CHECK(centre_mm.cwiseAbs().maxCoeff() < 32767, "stylus path",
                "tip at t = " << t << " s is beyond the Hydra's range in the device frame");
    hydra::Report r;
    r.sequence = static_cast<uint8_t>(i & 0xff);
    r.controllers[config.hydra_controller].position_mm = centre_mm;
    rec.reports.push_back({t, hydra::encode(r)});
  }
  return rec;
}

}  // namespace mugen::runtime::input

#include "capture/aravis/aravis_system.h"

#include <arv.h>

#include <algorithm>
#include <mutex>

namespace mugen::capture::aravis {

namespace {
std::mutex g_mutex;
const char* const kKnown[] = {"Fake", "GigEVision", "USB3Vision"};
}  // namespace

void configureInterfaces(const std::vector<std::string>& interfaces, bool discovery) {
  std::lock_guard<std::mutex> lock(g_mutex);
  std::vector<std::string> want = interfaces;
  if (want.empty()) want = {"GigEVision", "USB3Vision"};
  for (const char* id : kKnown) {
    const bool on = std::find(want.begin(), want.end(), id) != want.end() &&
                    (discovery || std::string(id) != "GigEVision");
    if (on)
      arv_enable_interface(id);
    else
      arv_disable_interface(id);
  }
}

std::vector<DiscoveredCamera> discover() {
  std::lock_guard<std::mutex> lock(g_mutex);
  arv_update_device_list();
  std::vector<DiscoveredCamera> out;
  const unsigned n = arv_get_n_devices();
  auto s = [](const char* p) { return p ? std::string(p) : std::string(); };
  for (unsigned i = 0; i < n; ++i)
    out.push_back({s(arv_get_device_id(i)), s(arv_get_device_serial_nbr(i)),
                   s(arv_get_device_address(i)), s(arv_get_device_model(i)),
                   s(arv_get_device_protocol(i))});
  return out;
}

}  // namespace mugen::capture::aravis

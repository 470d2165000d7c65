// Recorded input streams (record-input's JSON lines) through readRecording, every report then
// through its device's parser as a replay would send it.
#include "runtime/input/glove/glove.h"
#include "runtime/input/hydra/hydra.h"
#include "runtime/input/pen/pen.h"
#include "runtime/input/replay.h"
#include "runtime/input/spacemouse/spacemouse.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace mugen::runtime::input;
  MUGEN_FUZZ_BODY({
    const Recording rec = readRecording(mugen::fuzz::writeInput("input.jsonl", data, size));
    for (const auto& r : rec.reports) {
      const uint8_t* b = r.bytes.data();
      const size_t n = r.bytes.size();
      switch (rec.device) {
        case DeviceKind::kHydra: (void)hydra::parse(b, n); break;
        case DeviceKind::kSpaceMouse: (void)spacemouse::parse(b, n); break;
        case DeviceKind::kPen: (void)pen::parse(b, n); break;
        case DeviceKind::kGlove: (void)glove::parse(b, n); break;
      }
    }
  });
}

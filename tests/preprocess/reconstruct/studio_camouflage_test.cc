// The virtual studio must not dress its built-in actor in the room's colours: where a costume
// has the colour of the surface behind it, no test of a pixel against its plate can find the
// actor, and one camera that loses a part carves it from the hull for all (docs/reconstruction.md
// "Camouflage"). Trousers of the skirting board's colour let the lower cameras cut the jump's
// waist in flight (docs/skeletons.md, "Costume colours").
#include <gtest/gtest.h>

#include <cstdio>

#include "capture/studio/builtin_body.h"
#include "capture/studio/room.h"
#include "preprocess/reconstruct/segment.h"

namespace mugen {
namespace {

using studio::builtin::Region;

// Share of a texture's texels against which `albedo` is background to the default segmentation
// when both are lit alike (scaled by `light`).
double camouflagedShare(const Rgb& albedo, const Image& texture, double light) {
  const reconstruct::SegmentParams params;
  const float I[3] = {float(albedo[0] * light / 255), float(albedo[1] * light / 255),
                      float(albedo[2] * light / 255)};
  size_t hidden = 0, n = 0;
  for (size_t i = 0; i + 2 < texture.data.size(); i += 3, ++n) {
    const float B[3] = {float(texture.data[i] * light / 255), float(texture.data[i + 1] * light / 255),
                        float(texture.data[i + 2] * light / 255)};
    hidden += reconstruct::differsFromPlate(I, B, params) ? 0 : 1;
  }
  return double(hidden) / double(n);
}

TEST(StudioCamouflage, EveryActorColourStandsOutFromTheWallsAndTheFloor) {
  const Image wall = studio::wallTexture(256, 512, 3.0, 1);
  const Image floor = studio::floorTexture(256, 1);
  const std::pair<Region, const char*> regions[] = {{Region::kSkin, "skin"},
                                                    {Region::kHair, "hair"},
                                                    {Region::kShirt, "shirt"},
                                                    {Region::kTrousers, "trousers"},
                                                    {Region::kShoes, "shoes"}};
  for (const auto& [region, name] : regions) {
    const Rgb c = studio::builtin::regionColor(region);
    for (double light : {0.5, 1.0}) {
      const double on_wall = camouflagedShare(c, wall, light), on_floor = camouflagedShare(c, floor, light);
      std::printf("%-8s light %.1f: hidden against %.2f %% of the wall, %.2f %% of the floor\n", name, light,
                  100 * on_wall, 100 * on_floor);
      // The skirting board is 4 % of the wall: a costume its colour hides on all of it (the
      // former grey-brown trousers: 3.91 %).
      EXPECT_LT(on_wall, 0.005) << name << " at light " << light;
      // Brown hair (58, 38, 24) has the floor's hue: the segmentation took it for a shadow on
      // 30 % of the planks, and the upper cameras cut the top off the squatting actor's bent
      // head (docs/skeletons.md, "Costume colours"). Auburn passes.
      EXPECT_LT(on_floor, 0.005) << name << " at light " << light;
    }
  }
  // The two colours the actor wore before fail the same test.
  EXPECT_GT(camouflagedShare({62, 58, 52}, wall, 1.0), 0.03) << "the old grey-brown trousers";
  EXPECT_GT(camouflagedShare({58, 38, 24}, floor, 1.0), 0.1) << "the old brown hair";
}

}  // namespace
}  // namespace mugen

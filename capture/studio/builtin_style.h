// The built-in humanoid's variation: body proportions, skin tone, hair, clothes, colours and an
// accessory. Seed 0 (plain "builtin") is the demo's actor; seed N >= 1 draws a varied performer
// with the same 22-joint skeleton and the same motions. Keys of an actor spec
// ("builtin:seed=7,hair=buns") or a costume file override single fields (docs/actors.md).
#pragma once

#include <array>
#include <cstdint>
#include <nlohmann/json_fwd.hpp>
#include <string>

#include "core/mesh.h"

namespace mugen::studio::builtin {

// Colour regions of the skin; each shape of the body is dressed in one.
enum class Region { kSkin, kHair, kShirt, kTrousers, kShoes, kCoat, kAccessory };
constexpr int kRegionCount = 7;

enum class Hair { kShort, kLong, kPonytail, kBuns };
enum class Clothes { kTight, kLoose, kSkirt, kCoat };
enum class Accessory { kNone, kHat, kBag };

// Multipliers on the demo actor's measures (1 everywhere: the demo actor).
struct Proportions {
  double height = 1;     // everything, uniformly
  double legs = 1;       // hip, knee and ankle heights (the torso rides on them)
  double torso = 1;      // hip to neck
  double arms = 1;       // shoulder to fingertip
  double shoulders = 1;  // shoulder width
  double hips = 1;       // hip width
  double girth = 1;      // trunk thickness
  double limbs = 1;      // neck, arm and leg thickness
};

struct Style {
  uint64_t seed = 0;
  Proportions body;
  Hair hair = Hair::kShort;
  int buns = 2;                 // with Hair::kBuns: 1 (at the back) or 2 (on top, either side)
  Clothes clothes = Clothes::kTight;
  bool long_sleeves = false;    // the coat always has them
  bool bare_legs = false;       // under a skirt: skin, else the trousers' colour (tights)
  double hem = 0.50;            // skirt or coat hem height, as a height of the demo actor, metres
  Accessory accessory = Accessory::kNone;
  std::array<Rgb, kRegionCount> colors = {{{224, 176, 146},  // skin
                                           {110, 46, 28},    // hair: auburn
                                           {38, 92, 168},    // shirt: blue
                                           {46, 56, 92},     // trousers: denim
                                           {122, 46, 30},    // shoes: red-brown
                                           {70, 70, 74},     // coat
                                           {150, 40, 40}}};  // accessory
  Rgb& color(Region r) { return colors[static_cast<int>(r)]; }
  Rgb color(Region r) const { return colors[static_cast<int>(r)]; }
};

// The ten swatches of the Monk Skin Tone scale (lightest first): the cast's skin tones lie on it.
const std::array<Rgb, 10>& monkSkinTones();

// Seed 0: the demo actor. Seed N >= 1: skin tone N-1 mod 10 of the Monk scale (a little towards
// the next darker one), everything else drawn from the seed.
Style styleFromSeed(uint64_t seed);

// "builtin" or "builtin:KEY=VALUE,..." (keys below); a `costume=FILE` key reads a JSON object
// of the same keys from FILE ("color" may be an object of region names). `seed` is applied
// first, the other keys override what it drew. Throws mugen::Error naming the key.
//   seed, hair (short|long|ponytail|buns), buns (1|2), clothes (tight|loose|skirt|coat),
//   sleeves (short|long), legs_bare (true|false), hem (metres), accessory (none|hat|bag),
//   height, legs, torso, arms, shoulders, hips, girth, limbs (multipliers),
//   color.skin, color.hair, color.shirt, color.trousers, color.shoes, color.coat,
//   color.accessory ("#rrggbb", or [r, g, b] in a file)
Style parseStyle(const std::string& spec);

// Every field, as the keys parseStyle reads (a costume file that reproduces the style).
nlohmann::json styleJson(const Style& s);
std::string describe(const Style& s);  // one line: height, skin, hair, clothes, accessory

}  // namespace mugen::studio::builtin

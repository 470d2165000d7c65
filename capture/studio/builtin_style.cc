#include "capture/studio/builtin_style.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "core/error.h"
#include "core/fileio.h"

namespace mugen::studio::builtin {
namespace {

using nlohmann::json;

// splitmix64: the same draws on every platform and standard library (std's distributions are
// not specified bit for bit).
struct Rng {
  uint64_t state;
  uint64_t next() {
    uint64_t z = (state += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }
  double uniform(double a, double b) { return a + (b - a) * double(next() >> 11) * 0x1.0p-53; }
  int pick(int n) { return static_cast<int>(uniform(0, n)) % n; }
  bool chance(double p) { return uniform(0, 1) < p; }
};

uint8_t byte(double v) { return static_cast<uint8_t>(std::clamp(std::lround(v), 0l, 255l)); }

Rgb mix(const Rgb& a, const Rgb& b, double t) {
  return {byte(a[0] + t * (b[0] - a[0])), byte(a[1] + t * (b[1] - a[1])), byte(a[2] + t * (b[2] - a[2]))};
}

Rgb fromHsv(double h, double s, double v) {
  const double c = v * s, hp = std::fmod(h, 360.0) / 60, x = c * (1 - std::abs(std::fmod(hp, 2.0) - 1));
  double r = 0, g = 0, b = 0;
  if (hp < 1) r = c, g = x;
  else if (hp < 2) r = x, g = c;
  else if (hp < 3) g = c, b = x;
  else if (hp < 4) g = x, b = c;
  else if (hp < 5) r = x, b = c;
  else r = c, b = x;
  const double m = v - c;
  return {byte(255 * (r + m)), byte(255 * (g + m)), byte(255 * (b + m))};
}

// The room's own colours (room.cc): plaster, the dado, the chair rail, the skirting board, and
// the floor's planks from walnut to honey.
const std::vector<Rgb>& roomColors() {
  static const std::vector<Rgb> c = {{196, 190, 174}, {122, 138, 136}, {228, 224, 214},
                                     {74, 64, 58},    {128, 86, 52},   {159, 106, 63},
                                     {190, 126, 74}};
  return c;
}

// A garment's colour: a third of the time one of the room's, a little off; else any hue.
Rgb garmentColor(Rng& rng) {
  if (rng.chance(1.0 / 3)) {
    const Rgb& r = roomColors()[rng.pick(static_cast<int>(roomColors().size()))];
    return {byte(r[0] + rng.uniform(-12, 12)), byte(r[1] + rng.uniform(-12, 12)),
            byte(r[2] + rng.uniform(-12, 12))};
  }
  return fromHsv(rng.uniform(0, 360), rng.uniform(0.05, 0.85), rng.uniform(0.12, 0.92));
}

Rgb hairColor(Rng& rng) {
  static const Rgb natural[] = {{22, 19, 18},  {48, 32, 24},   {84, 56, 36},   {110, 46, 28},
                                {196, 160, 98}, {152, 150, 144}};
  if (rng.chance(0.15)) return fromHsv(rng.uniform(0, 360), rng.uniform(0.4, 0.9), rng.uniform(0.3, 0.8));
  return natural[rng.pick(6)];
}

const char* kHairNames[] = {"short", "long", "ponytail", "buns"};
const char* kClothesNames[] = {"tight", "loose", "skirt", "coat"};
const char* kAccessoryNames[] = {"none", "hat", "bag"};
const char* kRegionNames[] = {"skin", "hair", "shirt", "trousers", "shoes", "coat", "accessory"};

template <size_t N>
int enumValue(const char* const (&names)[N], const std::string& value, const std::string& where) {
  std::string known;
  for (size_t i = 0; i < N; ++i) {
    if (value == names[i]) return static_cast<int>(i);
    known += (i ? ", " : "") + std::string(names[i]);
  }
  throw Error(where, "unknown value '" + value + "'; known: " + known);
}

std::string hex(const Rgb& c) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "#%02x%02x%02x", c[0], c[1], c[2]);
  return buf;
}

Rgb parseColor(const json& v, const std::string& where) {
  if (v.is_array()) {
    MUGEN_CHECK(v.size() == 3, where, "a colour is [r, g, b], got " << v.dump());
    Rgb c;
    for (int i = 0; i < 3; ++i) {
      MUGEN_CHECK(v[i].is_number_integer() && v[i].get<int64_t>() >= 0 && v[i].get<int64_t>() <= 255,
                  where, "colour channels are integers 0-255, got " << v.dump());
      c[i] = static_cast<uint8_t>(v[i].get<int>());
    }
    return c;
  }
  const std::string s = v.is_string() ? v.get<std::string>() : v.dump();
  unsigned value = 0;
  const bool ok = s.size() == 7 && s[0] == '#' &&
                  std::from_chars(s.data() + 1, s.data() + 7, value, 16).ptr == s.data() + 7;
  MUGEN_CHECK(ok, where, "a colour is \"#rrggbb\" or [r, g, b], got " << s);
  return {static_cast<uint8_t>(value >> 16), static_cast<uint8_t>(value >> 8), static_cast<uint8_t>(value)};
}

double parseNumber(const json& v, const std::string& where, double lo, double hi) {
  double d = 0;
  if (v.is_number()) {
    d = v.get<double>();
  } else {
    const std::string s = v.is_string() ? v.get<std::string>() : v.dump();
    const auto r = std::from_chars(s.data(), s.data() + s.size(), d);
    MUGEN_CHECK(r.ec == std::errc() && r.ptr == s.data() + s.size(), where, "'" << s << "' is not a number");
  }
  MUGEN_CHECK(std::isfinite(d) && d >= lo && d <= hi, where, d << " is outside [" << lo << ", " << hi << "]");
  return d;
}

std::string text(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

uint64_t parseSeed(const json& v, const std::string& where) {
  const std::string s = text(v);
  uint64_t seed = 0;
  const auto r = std::from_chars(s.data(), s.data() + s.size(), seed);
  MUGEN_CHECK(!s.empty() && r.ec == std::errc() && r.ptr == s.data() + s.size(), where,
              "'" << s << "' is not a non-negative integer");
  return seed;
}

bool parseBool(const json& v, const std::string& where) {
  if (v.is_boolean()) return v.get<bool>();
  const std::string s = text(v);
  MUGEN_CHECK(s == "true" || s == "false", where, "'" << s << "' is not true or false");
  return s == "true";
}

// One key other than seed and costume.
void apply(Style* s, const std::string& key, const json& v, const std::string& where_prefix) {
  const std::string where = where_prefix + key;
  Proportions& p = s->body;
  struct Factor { const char* name; double* value; double lo, hi; };
  const Factor factors[] = {{"height", &p.height, 0.8, 1.2},   {"legs", &p.legs, 0.85, 1.15},
                            {"torso", &p.torso, 0.85, 1.15},   {"arms", &p.arms, 0.85, 1.15},
                            {"shoulders", &p.shoulders, 0.8, 1.2}, {"hips", &p.hips, 0.8, 1.25},
                            {"girth", &p.girth, 0.8, 1.4},     {"limbs", &p.limbs, 0.8, 1.3}};
  for (const Factor& f : factors)
    if (key == f.name) {
      *f.value = parseNumber(v, where, f.lo, f.hi);
      return;
    }
  if (key.rfind("color.", 0) == 0) {
    const int r = enumValue(kRegionNames, key.substr(6), where);
    s->colors[r] = parseColor(v, where);
  } else if (key == "hair") {
    s->hair = static_cast<Hair>(enumValue(kHairNames, text(v), where));
  } else if (key == "buns") {
    const double n = parseNumber(v, where, 1, 2);
    MUGEN_CHECK(n == 1 || n == 2, where, "buns is 1 or 2, got " << n);
    s->buns = static_cast<int>(n);
  } else if (key == "clothes") {
    s->clothes = static_cast<Clothes>(enumValue(kClothesNames, text(v), where));
  } else if (key == "sleeves") {
    const char* names[] = {"short", "long"};
    s->long_sleeves = enumValue(names, text(v), where) == 1;
  } else if (key == "legs_bare") {
    s->bare_legs = parseBool(v, where);
  } else if (key == "hem") {
    s->hem = parseNumber(v, where, 0.3, 0.8);
  } else if (key == "accessory") {
    s->accessory = static_cast<Accessory>(enumValue(kAccessoryNames, text(v), where));
  } else {
    throw Error(where, "unknown key '" + key +
                           "'; known: seed, costume, hair, buns, clothes, sleeves, legs_bare, hem, "
                           "accessory, height, legs, torso, arms, shoulders, hips, girth, limbs, "
                           "color.<skin|hair|shirt|trousers|shoes|coat|accessory>");
  }
}

// A costume file's keys, flattened ("color": {"skin": ...} becomes color.skin), in file order.
std::vector<std::pair<std::string, json>> costumeKeys(const std::string& path) {
  const json j = readJsonFile(path);
  MUGEN_CHECK(j.is_object(), path, "a costume file is a JSON object of style keys");
  std::vector<std::pair<std::string, json>> out;
  for (const auto& [k, v] : j.items()) {
    if (k == "color" && v.is_object())
      for (const auto& [r, c] : v.items()) out.emplace_back("color." + r, c);
    else
      out.emplace_back(k, v);
  }
  return out;
}

}  // namespace

const std::array<Rgb, 10>& monkSkinTones() {
  static const std::array<Rgb, 10> tones = {{{246, 237, 228}, {243, 231, 219}, {247, 234, 208},
                                             {234, 218, 186}, {215, 189, 150}, {160, 126, 86},
                                             {130, 92, 67},   {96, 65, 52},    {58, 49, 42},
                                             {41, 36, 32}}};
  return tones;
}

Style styleFromSeed(uint64_t seed) {
  Style s;
  s.seed = seed;
  if (seed == 0) return s;
  Rng rng{seed * 0x2545f4914f6cdd1dull + 0x6a09e667f3bcc909ull};
  const auto& tones = monkSkinTones();
  const int tone = static_cast<int>((seed - 1) % 10);
  s.color(Region::kSkin) = mix(tones[tone], tones[std::min(tone + 1, 9)], rng.uniform(0, 0.35));
  Proportions& p = s.body;
  p.height = rng.uniform(0.90, 1.07);
  p.legs = rng.uniform(0.94, 1.06);
  p.torso = rng.uniform(0.94, 1.06);
  p.arms = rng.uniform(0.95, 1.05);
  p.shoulders = rng.uniform(0.88, 1.10);
  p.hips = rng.uniform(0.92, 1.14);
  p.girth = rng.uniform(0.88, 1.30);
  p.limbs = rng.uniform(0.88, 1.22);
  s.hair = static_cast<Hair>(rng.pick(4));
  s.buns = 1 + rng.pick(2);
  s.clothes = static_cast<Clothes>(rng.pick(4));
  s.long_sleeves = rng.chance(0.5);
  s.bare_legs = rng.chance(0.5);
  s.hem = s.clothes == Clothes::kSkirt ? rng.uniform(0.40, 0.62) : rng.uniform(0.38, 0.55);
  const double a = rng.uniform(0, 1);
  s.accessory = a < 0.5 ? Accessory::kNone : a < 0.75 ? Accessory::kHat : Accessory::kBag;
  s.color(Region::kHair) = hairColor(rng);
  for (Region r : {Region::kShirt, Region::kTrousers, Region::kCoat, Region::kAccessory})
    s.color(r) = garmentColor(rng);
  s.color(Region::kShoes) = fromHsv(rng.uniform(0, 360), rng.uniform(0.1, 0.6), rng.uniform(0.08, 0.45));
  return s;
}

Style parseStyle(const std::string& spec) {
  const std::string kWhere = "actor '" + spec + "'";
  MUGEN_CHECK(spec.rfind("builtin", 0) == 0, kWhere, "not a built-in actor spec");
  if (spec == "builtin") return Style{};
  MUGEN_CHECK(spec.size() > 8 && spec[7] == ':', kWhere,
              "expected builtin or builtin:KEY=VALUE,... (e.g. builtin:seed=3)");
  std::vector<std::pair<std::string, json>> keys;
  const std::string body = spec.substr(8);
  for (size_t at = 0; at <= body.size();) {
    const size_t end = std::min(body.find(',', at), body.size());
    const std::string item = body.substr(at, end - at);
    const size_t eq = item.find('=');
    MUGEN_CHECK(eq != std::string::npos && eq > 0, kWhere, "'" << item << "' is not KEY=VALUE");
    keys.emplace_back(item.substr(0, eq), json(item.substr(eq + 1)));
    at = end + 1;
  }
  // The costume file's keys come where the costume key stands; the seed goes first of all.
  std::vector<std::pair<std::string, std::string>> where;  // key -> where prefix
  std::vector<std::pair<std::string, json>> flat;
  for (const auto& [k, v] : keys) {
    if (k == "costume") {
      const std::string path = text(v);
      for (auto& kv : costumeKeys(path)) {
        flat.push_back(kv);
        where.emplace_back(kv.first, path + ": ");
      }
    } else {
      flat.emplace_back(k, v);
      where.emplace_back(k, kWhere + ": ");
    }
  }
  Style s;
  for (size_t i = 0; i < flat.size(); ++i)
    if (flat[i].first == "seed") s = styleFromSeed(parseSeed(flat[i].second, where[i].second + "seed"));
  for (size_t i = 0; i < flat.size(); ++i)
    if (flat[i].first != "seed") apply(&s, flat[i].first, flat[i].second, where[i].second);
  return s;
}

json styleJson(const Style& s) {
  const Proportions& p = s.body;
  json colors = json::object();
  for (int r = 0; r < kRegionCount; ++r) colors[kRegionNames[r]] = hex(s.colors[r]);
  return {{"seed", s.seed},
          {"height", p.height}, {"legs", p.legs}, {"torso", p.torso}, {"arms", p.arms},
          {"shoulders", p.shoulders}, {"hips", p.hips}, {"girth", p.girth}, {"limbs", p.limbs},
          {"hair", kHairNames[static_cast<int>(s.hair)]}, {"buns", s.buns},
          {"clothes", kClothesNames[static_cast<int>(s.clothes)]},
          {"sleeves", s.long_sleeves ? "long" : "short"}, {"legs_bare", s.bare_legs},
          {"hem", s.hem}, {"accessory", kAccessoryNames[static_cast<int>(s.accessory)]},
          {"color", colors}};
}

std::string describe(const Style& s) {
  std::string hair = kHairNames[static_cast<int>(s.hair)];
  if (s.hair == Hair::kBuns) hair = s.buns == 1 ? "one bun" : "two buns";
  std::string clothes = kClothesNames[static_cast<int>(s.clothes)];
  if (s.clothes == Clothes::kSkirt) clothes += s.bare_legs ? " (bare legs)" : " (tights)";
  if (s.clothes != Clothes::kCoat) clothes += s.long_sleeves ? ", long sleeves" : ", short sleeves";
  char buf[256];
  std::snprintf(buf, sizeof buf, "seed %llu: x%.3f, skin %s, hair %s %s, %s, shirt %s, %s %s%s%s",
                static_cast<unsigned long long>(s.seed), s.body.height,
                hex(s.color(Region::kSkin)).c_str(), hair.c_str(), hex(s.color(Region::kHair)).c_str(),
                clothes.c_str(), hex(s.color(Region::kShirt)).c_str(),
                s.clothes == Clothes::kCoat ? "coat" : s.clothes == Clothes::kSkirt ? "skirt" : "trousers",
                hex(s.color(s.clothes == Clothes::kCoat ? Region::kCoat : Region::kTrousers)).c_str(),
                s.accessory == Accessory::kNone ? "" : ", ",
                s.accessory == Accessory::kNone ? "" : kAccessoryNames[static_cast<int>(s.accessory)]);
  return buf;
}

}  // namespace mugen::studio::builtin

#include "capture/config/studio_config.h"

#include <gtest/gtest.h>

#include "core/error.h"
#include "tests/support/test_support.h"

using namespace mugen;
using namespace mugen::capture;

TEST(StudioConfig, ExamplesInConfigParse) {
  for (const char* name : {"studio.example.json", "studio-software-trigger.example.json", "studio-fake.json"}) {
    const auto c = StudioConfig::load(test::sourceDir() + "/config/" + name);
    EXPECT_FALSE(c.cameras.empty()) << name;
  }
  const auto c = StudioConfig::load(test::sourceDir() + "/config/studio.example.json");
  EXPECT_EQ(c.sync, SyncMode::kHardware);
  EXPECT_FALSE(c.discovery);
  EXPECT_EQ(c.cameras[0].address, "192.168.10.11");
  EXPECT_EQ(c.cameras[0].pixel_format, PixelFormat::kBayerRG8);
  EXPECT_EQ(c.cameras[0].trigger, Trigger::kLine);
  EXPECT_EQ(c.cameras[0].trigger_line, "Line1");
  EXPECT_EQ(c.cameras[2].interface_address, "192.168.10.1");
  EXPECT_EQ(c.rig, test::sourceDir() + "/config/rig.json");  // relative to the config
}

TEST(StudioConfig, BadConfigsNameTheField) {
  auto why = [](const std::string& text) {
    try {
      StudioConfig::parse(text, "studio.json");
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(why("{\"cameras\": []}").find("non-empty array \"cameras\""), std::string::npos);
  EXPECT_NE(why("{\"cameras\": [{\"name\": \"a\"}]}").find("exactly one of serial, address, device_id"), std::string::npos);
  EXPECT_NE(why("{\"aravis\": {\"discovery\": false}, \"cameras\": [{\"name\": \"a\", \"serial\": \"1\"}]}")
                .find("needs discovery"),
            std::string::npos);
  EXPECT_NE(why("{\"cameras\": [{\"name\": \"a\", \"address\": \"1.2.3.4\"}, {\"name\": \"a\", \"address\": \"1.2.3.5\"}]}")
                .find("cameras[1].name"),
            std::string::npos);
  EXPECT_NE(why("{\"sync\": {\"mode\": \"hardware\"}, \"cameras\": [{\"name\": \"a\", \"address\": \"1.2.3.4\", \"trigger\": \"free\"}]}")
                .find("must be triggered"),
            std::string::npos);
  EXPECT_NE(why("{\"fps\": \"fast\", \"cameras\": []}").find("fps"), std::string::npos);
  EXPECT_NE(why("{\"cameras\": [{\"name\": \"a\", \"address\": \"1.2.3.4\", \"packet_size\": 10}]}").find("packet_size"),
            std::string::npos);
  EXPECT_NE(why("{\"cameras\": [{\"name\": \"v\", \"backend\": \"v4l2\"}]}").find("device path"), std::string::npos);
  EXPECT_NE(why("{\"cameras\": [").find("studio.json at offset"), std::string::npos);
}

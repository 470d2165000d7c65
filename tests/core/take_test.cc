#include "core/take.h"

#include <gtest/gtest.h>
#include <sched.h>
#include <sys/mount.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/fileio.h"
#include "core/take_layout.h"
#include "tests/support/images.h"
#include "tests/support/files.h"
#include "tests/support/test_support.h"
#include "tests/support/cameras.h"

namespace fs = std::filesystem;
using mugen::Error;
using mugen::Image;
using mugen::PixelFormat;
using mugen::TakeInfo;
using mugen::TakeReader;
using mugen::TakeWriter;

namespace {

// A pattern that differs per camera, frame and pixel, so a swapped or shifted frame shows.
Image pattern(int w, int h, PixelFormat f, int cam, uint32_t frame) {
  Image img = mugen::test::blankImage(w, h, f);
  for (size_t i = 0; i < img.data.size(); ++i)
    img.data[i] = static_cast<uint8_t>(i * 7 + cam * 31 + frame * 13);
  return img;
}

struct Fixture {
  mugen::Rig rig;
  TakeInfo info;
  Fixture() {
    const std::pair<const char*, PixelFormat> cams[] = {
        {"cam0", PixelFormat::kMono8}, {"cam1", PixelFormat::kRgb8}, {"cam2", PixelFormat::kBayerRG8}};
    info.source = "test";
    info.fps = 25;
    for (auto [name, f] : cams) {
      mugen::TakeCamera c;
      c.name = name;
      c.serial = std::string("SN-") + name;
      c.width = 16;
      c.height = 12;
      c.format = f;
      info.cameras.push_back(c);
      rig.cameras.push_back(mugen::test::pinholeCamera(name, 16, 12, 20, 20, 8, 6));
    }
    rig.name = "test-rig";
  }
  std::vector<std::optional<Image>> set(uint32_t s) const {
    std::vector<std::optional<Image>> out;
    for (size_t i = 0; i < info.cameras.size(); ++i)
      out.push_back(pattern(info.cameras[i].width, info.cameras[i].height, info.cameras[i].format,
                            static_cast<int>(i), s));
    return out;
  }
  // Sets 0..n-1 complete.
  void write(const std::string& dir, uint32_t n, bool finish = true) const {
    TakeWriter w(dir, rig, info);
    for (uint32_t s = 0; s < n; ++s) w.writeSet(s, s / info.fps, set(s));
    if (finish) w.finish();
  }
};

using mugen::test::expectError;

// DIR/take holding the fixture's sets 0..n-1; returns that path.
std::string writtenTake(const mugen::test::TempDir& tmp, uint32_t n, bool finish = true) {
  const std::string dir = tmp.str("take");
  Fixture().write(dir, n, finish);
  return dir;
}

void flipByte(const std::string& path, uint64_t offset) {
  mugen::test::flipFileByte(path, static_cast<long>(offset));
}

constexpr uint64_t kFileHeader = 96, kRecordHeader = 48;

}  // namespace

TEST(Take, RoundTripKeepsEveryPixelAndTheCounts) {
  mugen::test::TempDir tmp;
  const std::string dir = tmp.str("take");
  Fixture fx;
  {
    TakeWriter w(dir, fx.rig, fx.info);
    w.writeSet(0, 0.0, fx.set(0));
    auto s1 = fx.set(1);
    s1[1].reset();  // cam1 missing in set 1
    w.writeSet(1, 0.04, s1);
    // Set 2 lost entirely (never delivered); set 3 arrives.
    w.writeSet(3, 0.12, fx.set(3));
    w.countDropped(2, 4);
    w.writeBackground(0, pattern(16, 12, PixelFormat::kMono8, 9, 9));
    w.writeBackground(1, pattern(16, 12, PixelFormat::kRgb8, 8, 8));
    w.finish();
  }
  TakeReader r(dir);
  EXPECT_EQ(r.frameCount(), 4u);
  EXPECT_EQ(r.cameraCount(), 3u);
  EXPECT_EQ(r.info().status, "complete");
  EXPECT_EQ(r.info().source, "test");
  EXPECT_DOUBLE_EQ(r.info().fps, 25);
  EXPECT_EQ(r.info().incomplete_sets, (std::vector<uint32_t>{1, 2}));
  EXPECT_EQ(r.info().dropped_sets, 1u);
  EXPECT_EQ(r.info().cameras[0].serial, "SN-cam0");
  EXPECT_EQ(r.info().cameras[2].format, PixelFormat::kBayerRG8);
  EXPECT_EQ(r.info().cameras[1].incomplete, 2u);
  EXPECT_EQ(r.info().cameras[0].incomplete, 1u);
  EXPECT_EQ(r.info().cameras[2].dropped, 4u);
  EXPECT_EQ(r.info().cameras[1].frames_recorded, 2u);
  EXPECT_EQ(r.cameraIndex("cam2"), 2);
  EXPECT_EQ(r.cameraIndex("nope"), -1);
  EXPECT_EQ(r.rig().cameras.size(), 3u);
  for (uint32_t s : {0u, 1u, 3u}) {
    const auto got = r.readSet(s);
    const auto want = fx.set(s);
    for (size_t i = 0; i < 3; ++i) {
      if (s == 1 && i == 1) {
        EXPECT_FALSE(got[i].has_value());
        continue;
      }
      ASSERT_TRUE(got[i].has_value()) << "set " << s << " cam " << i;
      EXPECT_EQ(got[i]->data, want[i]->data) << "set " << s << " cam " << i;
      EXPECT_EQ(got[i]->format, want[i]->format);
    }
  }
  for (const auto& img : r.readSet(2)) EXPECT_FALSE(img.has_value());
  ASSERT_TRUE(r.background(0).has_value());
  EXPECT_EQ(r.background(0)->data, pattern(16, 12, PixelFormat::kMono8, 9, 9).data);
  EXPECT_EQ(r.background(1)->data, pattern(16, 12, PixelFormat::kRgb8, 8, 8).data);
  EXPECT_FALSE(r.background(2).has_value());
  EXPECT_NE(expectError([&] { r.readSet(4); }).find("frame 4"), std::string::npos);
  EXPECT_EQ(r.groundTruthMeshPath(7), dir + "/ground_truth/frame_000007.ply");
}

TEST(Take, WriterRejectsMismatchedImagesAndOrder) {
  mugen::test::TempDir tmp;
  Fixture fx;
  TakeWriter w(tmp.str("take"), fx.rig, fx.info);
  auto bad = fx.set(0);
  bad[2] = pattern(8, 8, PixelFormat::kBayerRG8, 2, 0);
  expectError([&] { w.writeSet(0, 0, bad); }, {"camera cam2", "8x8"});
  w.writeSet(5, 0, fx.set(5));
  EXPECT_NE(expectError([&] { w.writeSet(5, 0, fx.set(5)); }).find("increasing"), std::string::npos);
  EXPECT_NE(expectError([&] { TakeWriter again(tmp.str("take"), fx.rig, fx.info); }).find("already contains"),
            std::string::npos);
}

TEST(Take, UnfinishedTakeAsksForRecovery) {
  mugen::test::TempDir tmp;
  const std::string dir = writtenTake(tmp, 3, /*finish=*/false);
  expectError([&] { TakeReader r(dir); }, {"recover"});
  fs::remove(dir + "/take.json");
  expectError([&] { TakeReader r(dir); }, {"take.json", "recover"});
}

TEST(Take, TruncatedFrameFileNamesFileCameraAndFrame) {
  mugen::test::TempDir tmp;
  const std::string dir = writtenTake(tmp, 4);
  const std::string cam1 = dir + "/frames/cam1.frames";
  const uint64_t rec = kRecordHeader + 16 * 12 * 3;
  fs::resize_file(cam1, kFileHeader + 3 * rec + 100);  // set 3's payload cut short
  TakeReader r(dir);
  EXPECT_TRUE(r.readImage(2, 1).has_value());
  expectError([&] { r.readImage(3, 1); },
              {"cam1.frames", "offset " + std::to_string(kFileHeader + 3 * rec), "camera cam1", "frame 3", "truncated"});
  // Cut inside set 2's header: the index now points past the end; the reader refuses at open.
  fs::resize_file(cam1, kFileHeader + 2 * rec + 10);
  expectError([&] { TakeReader r2(dir); }, {"index.wal", "camera cam1", "past the end"});
  fs::resize_file(cam1, 40);
  expectError([&] { TakeReader r3(dir); }, {"cam1.frames at offset 0", "truncated"});
}

TEST(Take, CorruptedRecordsAreCaughtByTheirChecksums) {
  mugen::test::TempDir tmp;
  const std::string dir = writtenTake(tmp, 3);
  const std::string cam0 = dir + "/frames/cam0.frames";
  const uint64_t rec = kRecordHeader + 16 * 12;
  flipByte(cam0, kFileHeader + rec + kRecordHeader + 50);  // payload of set 1
  flipByte(cam0, kFileHeader + 2 * rec + 16);              // header (width) of set 2
  TakeReader r(dir);
  EXPECT_TRUE(r.readImage(0, 0).has_value());
  expectError([&] { r.readImage(1, 0); },
              {"cam0.frames at offset " + std::to_string(kFileHeader + rec), "frame 1", "payload checksum mismatch"});
  expectError([&] { r.readSet(2); }, {"camera cam0", "record header checksum mismatch"});
  // A wrong magic in the file header.
  flipByte(cam0, 0);
  expectError([&] { TakeReader r2(dir); }, {"bad magic"});
}

TEST(Take, CorruptedOrTruncatedIndexIsRejected) {
  mugen::test::TempDir tmp;
  const std::string dir = writtenTake(tmp, 3);
  const std::string wal = dir + "/frames/index.wal";
  const uint64_t entry = 20 + 8 * 3;
  {
    const auto backup = mugen::readFileBytes(wal);
    flipByte(wal, 16 + entry + 20);  // entry 1's offset for camera 0
    expectError([&] { TakeReader r(dir); }, {"index.wal at offset " + std::to_string(16 + entry), "checksum"});
    mugen::writeFileAtomic(wal, std::string(backup.begin(), backup.end()));
  }
  fs::resize_file(wal, 16 + 2 * entry + 5);
  expectError([&] { TakeReader r(dir); },
              {"index.wal at offset " + std::to_string(16 + 2 * entry), "truncated index entry"});
  fs::resize_file(wal, 16 + 2 * entry);
  expectError([&] { TakeReader r(dir); }, {"2 frame sets", "frame_count 3"});
  fs::resize_file(wal, 7);
  expectError([&] { TakeReader r(dir); }, {"index.wal at offset 0"});
}

TEST(Take, BadTakeJsonNamesTheField) {
  mugen::test::TempDir tmp;
  const std::string dir = writtenTake(tmp, 2);
  const std::string tj = dir + "/take.json";
  const nlohmann::json good = mugen::readJsonFile(tj);
  auto withJson = [&](const nlohmann::json& j) {
    mugen::writeJsonAtomic(tj, j);
    return expectError([&] { TakeReader r(dir); });
  };
  nlohmann::json j = good;
  j["version"] = 99;
  std::string e = withJson(j);
  EXPECT_NE(e.find("\"version\""), std::string::npos) << e;
  EXPECT_NE(e.find("99"), std::string::npos) << e;
  j = good;
  j["cameras"][1]["pixel_format"] = "YUV9000";
  e = withJson(j);
  EXPECT_NE(e.find("cameras[1].pixel_format"), std::string::npos) << e;
  j = good;
  j.erase("frame_count");
  e = withJson(j);
  EXPECT_NE(e.find("frame_count"), std::string::npos) << e;
  j = good;
  j["fps"] = -3;
  e = withJson(j);
  EXPECT_NE(e.find("fps"), std::string::npos) << e;
  j = good;
  j["cameras"][0]["width"] = 17;
  e = withJson(j);
  EXPECT_NE(e.find("cam0"), std::string::npos) << e;
  j = good;
  j["incomplete_sets"] = {5};
  e = withJson(j);
  EXPECT_NE(e.find("incomplete_sets"), std::string::npos) << e;
  mugen::writeFileAtomic(tj, "{\"version\": 1, \"source\": ");
  expectError([&] { TakeReader r(dir); }, {"take.json at offset", "invalid JSON"});
}

TEST(Take, RecoverAfterACrashDropsTheTornTail) {
  mugen::test::TempDir tmp;
  const std::string dir = tmp.str("take");
  Fixture fx;
  fx.write(dir, 10, /*finish=*/false);  // the writer "dies": no finish()
  // The crash hit while set 10 was being written: cam0's record is whole, cam1's half there,
  // and the index entry never made it.
  {
    TakeWriter probe(tmp.str("scratch"), fx.rig, fx.info);
    probe.writeSet(10, 0.4, fx.set(10));
  }
  const auto rec0 = mugen::readFileBytes(tmp.str("scratch/frames/cam0.frames"));
  const auto rec1 = mugen::readFileBytes(tmp.str("scratch/frames/cam1.frames"));
  {
    std::ofstream a(dir + "/frames/cam0.frames", std::ios::app | std::ios::binary);
    a.write(reinterpret_cast<const char*>(rec0.data() + kFileHeader), rec0.size() - kFileHeader);
    std::ofstream b(dir + "/frames/cam1.frames", std::ios::app | std::ios::binary);
    b.write(reinterpret_cast<const char*>(rec1.data() + kFileHeader), 200);
  }
  const auto res = mugen::recoverTake(dir);
  EXPECT_EQ(res.frame_sets, 10u);
  EXPECT_EQ(res.discarded_bytes, 200u);
  EXPECT_EQ(res.frames, 30u);
  TakeReader r(dir);
  EXPECT_EQ(r.frameCount(), 10u);
  EXPECT_EQ(r.info().status, "recovered");
  EXPECT_TRUE(r.info().incomplete_sets.empty());
  EXPECT_EQ(r.info().cameras[1].serial, "SN-cam1");
  for (uint32_t s = 0; s < 10; ++s) {
    const auto got = r.readSet(s);
    const auto want = fx.set(s);
    for (size_t i = 0; i < 3; ++i) {
      ASSERT_TRUE(got[i]);
      EXPECT_EQ(got[i]->data, want[i]->data) << "set " << s << " cam " << i;
    }
  }
}

TEST(Take, RecoverRebuildsTakeJsonFromTheFrameFiles) {
  mugen::test::TempDir tmp;
  const std::string dir = tmp.str("take");
  Fixture fx;
  {
    TakeWriter w(dir, fx.rig, fx.info);
    for (uint32_t s = 0; s < 6; ++s) {
      auto set = fx.set(s);
      if (s == 2) set[0].reset();
      w.writeSet(s, s * 0.04, set);
    }
  }
  fs::remove(dir + "/take.json");
  fs::remove(dir + "/frames/index.wal");
  const auto res = mugen::recoverTake(dir);
  EXPECT_EQ(res.frame_sets, 6u);
  TakeReader r(dir);
  ASSERT_EQ(r.cameraCount(), 3u);
  EXPECT_EQ(r.info().cameras[0].name, "cam0");
  EXPECT_EQ(r.info().cameras[1].format, PixelFormat::kRgb8);
  EXPECT_EQ(r.info().incomplete_sets, (std::vector<uint32_t>{2}));
  EXPECT_FALSE(r.readImage(2, 0).has_value());
  EXPECT_EQ(r.readImage(5, 2)->data, fx.set(5)[2]->data);
  EXPECT_NEAR(r.readImage(4, 1).has_value() ? 1 : 0, 1, 0);
}

TEST(Take, RecoverRejectsAFolderThatIsNoTake) {
  mugen::test::TempDir tmp;
  expectError([&] { mugen::recoverTake(tmp.str()); }, {"not a take"});
}

TEST(Image, PixelFormatNamesAndBayerDemosaic) {
  PixelFormat f;
  ASSERT_TRUE(mugen::parsePixelFormat("BayerGB8", &f));
  EXPECT_EQ(f, PixelFormat::kBayerGB8);
  EXPECT_STREQ(mugen::pixelFormatName(PixelFormat::kMono16), "Mono16");
  EXPECT_FALSE(mugen::parsePixelFormat("RGB9", &f));
  // A flat red scene seen through an RGGB mosaic: R at (0,0) only.
  Image raw{8, 8, PixelFormat::kBayerRG8, std::vector<uint8_t>(64, 0)};
  for (int y = 0; y < 8; y += 2)
    for (int x = 0; x < 8; x += 2) raw.data[y * 8 + x] = 200;
  const Image rgb = mugen::toRgb8(raw);
  const size_t mid = (4 * 8 + 4) * 3;
  EXPECT_GT(rgb.data[mid], 150);
  EXPECT_LT(rgb.data[mid + 1], 30);
  EXPECT_LT(rgb.data[mid + 2], 30);
}

namespace {

// In a child process with its own mount namespace: a 2 MiB tmpfs at `mnt` holds a take; a
// ballast file fills the disk after 5 sets, the next set fails, and finish("aborted") must still
// write take.json there. Returns "" when all held, a message otherwise, "skip: ..." when the
// namespace or the mount is not allowed here.
std::string fullDiskTake(const std::string& mnt) {
  if (::unshare(CLONE_NEWNS) != 0) return std::string("skip: unshare(CLONE_NEWNS): ") + std::strerror(errno);
  if (::mount("none", "/", nullptr, MS_REC | MS_PRIVATE, nullptr) != 0) return "skip: cannot make / private";
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=2m") != 0)
    return std::string("skip: cannot mount a tmpfs: ") + std::strerror(errno);
  const Fixture f;
  const std::string dir = mnt + "/take";
  std::string failure;
  {
    TakeWriter w(dir, f.rig, f.info);
    for (uint32_t s = 0; s < 5; ++s) w.writeSet(s, s / f.info.fps, f.set(s));
    {
      std::ofstream ballast(mnt + "/ballast", std::ios::binary);
      const std::vector<char> block(4096, 'x');
      while (ballast.write(block.data(), static_cast<std::streamsize>(block.size()))) {
      }
    }
    try {
      for (uint32_t s = 5; s < 1000; ++s) w.writeSet(s, s / f.info.fps, f.set(s));
      return "the full disk never failed a set";
    } catch (const Error& e) {
      failure = e.what();
    }
    if (failure.find("No space left") == std::string::npos) return "the failure names no full disk: " + failure;
    try {
      w.finish("aborted", failure);
    } catch (const Error& e) {
      return std::string("finish on the full disk threw: ") + e.what();
    }
  }
  if (fs::exists(mugen::take_detail::takeJsonReservePath(dir))) return "the reserve is still there";
  try {
    const TakeReader r(dir);
    if (r.info().status != "aborted") return "take.json says " + r.info().status;
    if (r.frameCount() < 5) return "only " + std::to_string(r.frameCount()) + " sets readable";
    for (uint32_t s = 0; s < 5; ++s)
      for (size_t c = 0; c < f.info.cameras.size(); ++c) {
        const auto img = r.readImage(s, c);
        if (!img || img->data != f.set(s)[c]->data) return "set " + std::to_string(s) + " differs";
      }
  } catch (const Error& e) {
    return std::string("the aborted take does not read: ") + e.what();
  }
  return "";
}

}  // namespace

// The frames fill the disk mid-take: the take still ends as aborted on that disk, and every set
// written before stays readable without `recover` (the writer keeps space for take.json).
TEST(Take, FullDiskEndsTheTakeAsAbortedAndKeepsWhatWasWritten) {
  mugen::test::TempDir tmp;
  const std::string msg_path = tmp.str("result.txt");
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    std::string msg;
    try {
      msg = fullDiskTake(tmp.str("mnt"));
    } catch (const std::exception& e) {
      msg = std::string("threw: ") + e.what();
    }
    std::ofstream(msg_path) << msg;
    ::_exit(0);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "the child died, status " << status;
  std::ifstream in(msg_path);
  const std::string msg((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (msg.rfind("skip: ", 0) == 0) GTEST_SKIP() << msg;
  EXPECT_EQ(msg, "");
}

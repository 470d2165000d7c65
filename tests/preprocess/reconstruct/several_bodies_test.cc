// A frame with two people and a ball: the mesh keeps every body the size filters pass, and the
// skeleton stage thins the largest (the performer) and lists the others.
#include <gtest/gtest.h>

#include "preprocess/reconstruct/pipeline.h"
#include "preprocess/skeleton/skeleton_from_volume.h"
#include "tests/preprocess/reconstruct/synthetic.h"

namespace mugen::reconstruct {
namespace {

using test::Sphere;

TEST(SeveralBodies, MeshKeepsEveryBodyAndTheSkeletonIsTheLargestOne) {
  std::vector<Sphere> scene = test::syntheticPerson();  // the performer, 1.75 m, at the origin
  for (Sphere s : test::syntheticPerson()) {            // a smaller partner, 1.4 m, 1.6 m away
    s.centre *= 0.8;
    s.radius *= 0.8;
    s.centre.x() += 1.6;
    scene.push_back(s);
  }
  scene.push_back({{0.8, 0.6, 1.2}, 0.12});  // the ball between them
  Rig rig;
  rig.name = "bodies";
  rig.cameras = test::ringCameras(8, 4.5, 2.0, Eigen::Vector3d(0.8, 0, 0.9), 640, 480, 420);
  FrameInput in;
  for (const Camera& c : rig.cameras) {
    Image m;
    m.width = c.width, m.height = c.height, m.format = PixelFormat::kMono8;
    m.data = test::ballsSilhouette(c, scene).data;
    in.masks.push_back(m);
    Image img;
    img.width = c.width, img.height = c.height;
    img.data.assign(img.expectedSize(), 128);
    in.images.push_back(img);
    in.plates.emplace_back();
  }
  ReconstructConfig config;
  config.segment.method = SegmentParams::Method::kMask;
  config.carve.voxel_size = 0.01;
  const Eigen::AlignedBox3d volume(Eigen::Vector3d(-0.8, -0.6, 0), Eigen::Vector3d(2.4, 0.9, 2));
  skeleton::SkeletonStats stats;
  const FrameOutput out = reconstructFrame(
      rig, in, config, volume, [&](const std::vector<uint8_t>& v, const std::string& where) {
        return skeleton::skeletonFromVdbStream(v, {}, &stats, where);
      });
  EXPECT_EQ(out.clip_frame.mesh.connectedComponents(), 3) << "two people and a ball";
  ASSERT_EQ(stats.bodies.size(), 3u);
  EXPECT_GT(stats.bodies[0].voxels, stats.bodies[1].voxels);
  EXPECT_GT(stats.bodies[1].voxels, stats.bodies[2].voxels);
  EXPECT_NEAR(stats.bodies[0].centre.x(), 0.0, 0.1);  // the performer
  EXPECT_NEAR(stats.bodies[1].centre.x(), 1.6, 0.1);  // the partner
  EXPECT_NEAR(stats.bodies[2].centre.z(), 1.2, 0.05);  // the ball
  const Skeleton& s = out.clip_frame.skeleton;
  ASSERT_TRUE(s.valid);
  for (const auto& n : s.nodes) EXPECT_LT(n.position.x(), 0.7) << "a node off the performer";
  EXPECT_GE(s.endpointCount(), 4);  // hands and feet at least
}

}  // namespace
}  // namespace mugen::reconstruct

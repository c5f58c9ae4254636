// ReplayWriter: the files it writes read back record for record (across its chunks), and the
// manifest says what is there.
#include "spinner/viewer/replay_writer.h"

#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "spinner/viewer/replay_records.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/temp_dir.h"

namespace spinner::viewer {
namespace {

ReplayManifest PosesAndFrames() {
  ReplayManifest m;
  m.study = "unit";
  m.vehicle.arm_length_m = 0.125;
  m.vehicle.rotor_radius_m = 0.0648;
  m.vehicle.rotor_angles_rad = {0.0, 2.0, 4.0};
  m.vehicle.lidar_position_B = {0.0, 0.0, 0.08};
  m.layers = {{Layer::kPoses}, {Layer::kFrames, 0, 0, 2000}};
  return m;
}

nlohmann::json ReadJson(const std::filesystem::path& file) {
  std::ifstream in(file);
  return nlohmann::json::parse(in);
}

TEST(ReplayWriterTest, WritesLengthPrefixedRecordsAcrossChunksAndAManifestThatCountsThem) {
  testing::TempDir tmp;
  const auto dir = tmp.path() / "replay";
  ReplayWriter writer(dir, PosesAndFrames());
  Bytes b;
  // 3 MB of frames: more than two chunks.
  FrameRecord f;
  f.origin = {1, 2, 3};
  for (int i = 0; i < 2000; ++i) {
    f.raw.emplace_back(1.0f + 0.001f * i, 2.0f, 3.0f);
    f.deskewed.emplace_back(1.0f, 2.0f + 0.001f * i, 3.0f);
    f.point_t.push_back(0.0);
  }
  const int frames = 110, poses = 1000;
  for (int k = 0; k < poses; ++k) {
    PoseRecord p;
    p.t = 0.01 * k;
    p.true_p = {static_cast<float>(k), 0.0f, 0.0f};
    EncodePose(p, &b);
    writer.Write(Layer::kPoses, b.data(), b.size());
    if (k < frames) {
      f.t_start = 0.01 * k;
      f.t = f.t_start + 0.1;
      f.frame_index = static_cast<std::uint32_t>(k);
      for (double& ti : f.point_t) ti = f.t_start;
      EncodeFrame(f, &b);
      writer.Write(Layer::kFrames, b.data(), b.size());
    }
  }
  EXPECT_EQ(writer.records(Layer::kPoses), 1000u);
  EXPECT_MESSAGE(writer.Write(Layer::kPlans, b.data(), b.size()), "plans", "not one of the replay's");
  EXPECT_MESSAGE(writer.Write(Layer::kPoses, b.data(), 6), "poses", "6 bytes", "multiple of 4");
  const ReplayManifest& m = writer.Finish();
  EXPECT_MESSAGE(writer.Write(Layer::kPoses, b.data(), b.size()), "after Finish");

  const std::vector<Bytes> pose_records = ReadRecordFile((dir / "poses.bin").string());
  ASSERT_EQ(pose_records.size(), 1000u);
  for (int k = 0; k < poses; ++k) {
    const PoseRecord p = DecodePose(pose_records[k].data(), pose_records[k].size());
    ASSERT_EQ(p.true_p.x(), static_cast<float>(k));
  }
  const std::vector<Bytes> frame_records = ReadRecordFile((dir / "frames.bin").string());
  ASSERT_EQ(frame_records.size(), 110u);
  for (int k = 0; k < frames; ++k) {
    ASSERT_EQ(DecodeFrame(frame_records[k].data(), frame_records[k].size()).frame_index,
              static_cast<std::uint32_t>(k));
  }
  EXPECT_GT(std::filesystem::file_size(dir / "frames.bin"), 2 * ReplayWriter::kChunkBytes);

  const nlohmann::json j = ReadJson(dir / "manifest.json");
  EXPECT_EQ(j.at("format"), "spinner-replay");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("study"), "unit");
  EXPECT_DOUBLE_EQ(j.at("t0").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(j.at("t1").get<double>(), 0.01 * 999);  // the last pose
  EXPECT_EQ(j.at("vehicle").at("rotors"), 3);
  EXPECT_DOUBLE_EQ(j.at("vehicle").at("lidar_position_B")[2].get<double>(), 0.08);
  EXPECT_EQ(j.at("vehicle").at("lidar_quaternion_B")[0], 1.0);
  const auto& layers = j.at("layers");
  ASSERT_EQ(layers.size(), 2u);
  EXPECT_EQ(layers.at("poses").at("file"), "poses.bin");
  EXPECT_EQ(layers.at("poses").at("records"), 1000);
  EXPECT_EQ(layers.at("poses").at("bytes"), 1000 * (4 + 112));
  EXPECT_EQ(layers.at("poses").at("bytes"), std::filesystem::file_size(dir / "poses.bin"));
  EXPECT_EQ(layers.at("frames").at("records"), 110);
  EXPECT_EQ(layers.at("frames").at("bytes"), std::filesystem::file_size(dir / "frames.bin"));
  EXPECT_EQ(layers.at("frames").at("point_budget"), 2000);
  EXPECT_FALSE(layers.contains("horizon"));
  EXPECT_FALSE(j.contains("live"));
  EXPECT_EQ(m.layers[0].records, 1000u);
}

TEST(ReplayWriterTest, AReplayWithoutRecordsHasEmptyFilesAndAZeroTimeRange) {
  testing::TempDir tmp;
  ReplayWriter writer(tmp.path() / "r", PosesAndFrames());
  writer.Finish();
  const nlohmann::json j = ReadJson(tmp.path() / "r" / "manifest.json");
  EXPECT_EQ(j.at("t1"), 0.0);
  EXPECT_EQ(j.at("layers").at("poses").at("records"), 0);
  EXPECT_EQ(std::filesystem::file_size(tmp.path() / "r" / "poses.bin"), 0u);
}

TEST(ReplayWriterTest, ALayerListedTwiceOrAnUnwritableFolderIsAnError) {
  testing::TempDir tmp;
  ReplayManifest m = PosesAndFrames();
  m.layers.push_back({Layer::kPoses});
  EXPECT_MESSAGE(ReplayWriter(tmp.path() / "a", m), "poses", "listed twice");
  const auto file = tmp.Write("plain_file", "x");
  EXPECT_MESSAGE(ReplayWriter(file / "replay", PosesAndFrames()), "cannot create", "plain_file");
}

TEST(ReplayWriterTest, TheLiveManifestSaysSo) {
  ReplayManifest m = PosesAndFrames();
  m.live = true;
  const nlohmann::json j = nlohmann::json::parse(FormatManifest(m));
  EXPECT_EQ(j.at("live"), true);
  EXPECT_EQ(j.at("layers").at("frames").at("records"), 0);
}

}  // namespace
}  // namespace spinner::viewer

// Stable grain ids in recordings (physics/io/recording.h, "grains/id"): written when the snapshot
// has them and read back; a recording made before they existed (tests/golden/small, by an older
// binary) still loads, with no ids, and id_of() falls back to the index in the frame.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <string>

#include "physics/io/recording.h"

namespace {

using namespace ss;
namespace fs = std::filesystem;

FrameSnapshot frame_with(const std::vector<int32_t>& ids) {
  FrameSnapshot f;
  f.scene_name = "ids";
  for (size_t k = 0; k < ids.size(); ++k) {
    f.x_m.push_back(1e-3 * double(k));
    f.y_m.push_back(1e-3);
    f.r_m.push_back(0.25e-3);
    f.vx_m_s.push_back(0);
    f.vy_m_s.push_back(0);
    f.omega_rad_s.push_back(0);
    f.fixed.push_back(0);
    f.active.push_back(1);
  }
  f.grain_id = ids;
  return f;
}

TEST(RecordingIds, GrainIdsRoundTripAndFrameWithoutIdsStaysWithout) {
  const fs::path d = fs::temp_directory_path() / ("sandslider_test_ids_" + std::to_string(::getpid()));
  fs::create_directories(d);
  const std::string path = (d / "ids.ssrec").string();
  {
    RecordingWriter w(path, "ids", "");
    w.append(frame_with({7, 8, 9}));
    w.append(frame_with({8, 9, 10, 11}));  // grain 7 left the window, 10 and 11 came in
    FrameSnapshot no_ids = frame_with({0, 1});
    no_ids.grain_id.clear();
    w.append(no_ids);
    w.close();
  }
  RecordingReader r(path);
  ASSERT_EQ(r.frames(), 3u);
  EXPECT_EQ(r.read(0).grain_id, (std::vector<int32_t>{7, 8, 9}));
  const FrameSnapshot f1 = r.read(1);
  EXPECT_EQ(f1.grain_id, (std::vector<int32_t>{8, 9, 10, 11}));
  EXPECT_EQ(f1.id_of(0), 8);
  const FrameSnapshot f2 = r.read(2);
  EXPECT_TRUE(f2.grain_id.empty());
  EXPECT_EQ(f2.id_of(1), 1);
  fs::remove_all(d);
}

TEST(RecordingIds, WrongLengthOfIdsIsRefused) {
  const fs::path d = fs::temp_directory_path() / ("sandslider_test_ids2_" + std::to_string(::getpid()));
  fs::create_directories(d);
  RecordingWriter w((d / "bad.ssrec").string(), "ids", "");
  FrameSnapshot f = frame_with({1, 2, 3});
  f.grain_id.pop_back();
  EXPECT_THROW(w.append(f), RecordingError);
  fs::remove_all(d);
}

TEST(RecordingIds, AnOldRecordingWithoutIdsStillLoads) {
  RecordingReader r(SANDSLIDER_SOURCE_DIR "/tests/golden/small/recording.ssrec");
  ASSERT_GT(r.frames(), 0u);
  for (size_t k = 0; k < r.frames(); ++k) {
    const FrameSnapshot f = r.read(k);
    EXPECT_TRUE(f.grain_id.empty()) << "frame " << k;
    ASSERT_GT(f.grain_count(), 0u);
    EXPECT_EQ(f.id_of(f.grain_count() - 1), static_cast<int32_t>(f.grain_count() - 1));
  }
}

}  // namespace

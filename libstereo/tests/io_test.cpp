#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/image_io.hpp"
#include "gridwalk/stereo/point_cloud.hpp"
#include "gridwalk/stereo/range_image.hpp"

namespace gridwalk::stereo {
namespace {

namespace fs = std::filesystem;
constexpr float kInf = std::numeric_limits<float>::infinity();

class IoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gridwalk_io_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

TEST_F(IoTest, PfmRoundTripKeepsInfinityAndStoresRowsBottomToTop) {
  cv::Mat1f d(3, 4);
  for (int i = 0; i < 12; ++i) d(i / 4, i % 4) = 0.25f * i;
  d(0, 1) = kInf;
  write_pfm(path("d.pfm"), d);
  const cv::Mat1f r = read_pfm(path("d.pfm"));
  ASSERT_EQ(r.size(), d.size());
  for (int i = 0; i < 12; ++i) EXPECT_EQ(r(i / 4, i % 4), d(i / 4, i % 4));
  // Middlebury layout: header "Pf\n4 3\n-1\n", then the last image row first, little-endian.
  const std::string bytes = read_file(path("d.pfm"));
  const size_t header = std::string("Pf\n4 3\n-1\n").size();
  ASSERT_EQ(bytes.substr(0, header), "Pf\n4 3\n-1\n");
  float first;
  std::memcpy(&first, bytes.data() + header, sizeof(float));
  EXPECT_EQ(first, d(2, 0));
  EXPECT_EQ(bytes.size(), header + 12 * sizeof(float));
}

TEST_F(IoTest, BadPfmFilesGiveErrorsNamingTheFile) {
  write_bytes_atomically(path("short.pfm"), "Pf\n4 3\n-1\nabc");
  write_bytes_atomically(path("text.pfm"), "hello world");
  write_bytes_atomically(path("colour.pfm"), "PF\n1 1\n-1\n123456789012");
  for (const std::string name : {"short.pfm", "text.pfm", "colour.pfm", "missing.pfm"}) {
    try {
      read_pfm(path(name));
      ADD_FAILURE() << name << " was accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(name), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(write_pfm(path("d.png"), cv::Mat1f(2, 2, 0.0f)), InputError);
}

// cv::imdecode copies a PFM to "__opencv_temp.XXXXXX" in /tmp (or OPENCV_TEMP_PATH) and leaves the
// copy there when the header is bad: one file a read, tens of thousands in a fuzzing run.
int opencv_temp_files(const fs::path& dir) {
  int n = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    n += e.path().filename().string().rfind("__opencv_temp", 0) == 0;
  return n;
}

TEST_F(IoTest, BadImagesLeaveNoTemporaryCopies) {
  ::setenv("OPENCV_TEMP_PATH", dir_.c_str(), 1);
  const int in_tmp = opencv_temp_files("/tmp");
  write_bytes_atomically(path("huge.pfm"), std::string("Pf\n100000 100000\n-1\n\0\0", 22));
  write_bytes_atomically(path("dims.pfm"), "Pf\n2-1 \n1 \x01\x02");
  write_bytes_atomically(path("huge_grey.pfm"), std::string("Pf\n100000 100000\n-1\n\0\0", 22));
  int refused = 0;
  for (const std::string name : {"huge.pfm", "dims.pfm"}) {
    try {
      read_pfm(path(name));
    } catch (const InputError& e) {
      refused += std::string(e.what()).find(name) != std::string::npos;
    }
  }
  try {
    read_grey_image(path("huge_grey.pfm"));
  } catch (const InputError& e) {
    refused += std::string(e.what()).find("huge_grey.pfm") != std::string::npos;
  }
  ::unsetenv("OPENCV_TEMP_PATH");
  EXPECT_EQ(refused, 3);
  EXPECT_EQ(opencv_temp_files(dir_), 0);
  EXPECT_LE(opencv_temp_files("/tmp"), in_tmp);
}

TEST_F(IoTest, RangeImageMatchesThePinholeModel) {
  StereoGeometry g;
  g.left.fx_px = 500;
  g.left.cx_px = 40;
  g.left.cy_px = 30;
  g.baseline_m = 0.1;
  g.doffs_px = 2;
  cv::Mat1f d(60, 80, 23.0f);  // Z = 500 * 0.1 / (23 + 2) = 2 m
  d(5, 7) = kInf;
  d(6, 7) = std::numeric_limits<float>::quiet_NaN();
  d(7, 7) = -2.5f;  // d + doffs < 0: no point
  const RangeImage r = disparity_to_range(d, g);
  EXPECT_EQ(r.valid_count(), 80 * 60 - 3);
  const cv::Vec3f p = r.p_C(50, 70);
  EXPECT_NEAR(p[2], 2.0, 1e-6);
  EXPECT_NEAR(p[0], (70 - 40) * 2.0 / 500, 1e-6);
  EXPECT_NEAR(p[1], (50 - 30) * 2.0 / 500, 1e-6);
  EXPECT_TRUE(std::isnan(r.p_C(5, 7)[0]));
  EXPECT_TRUE(std::isnan(r.p_C(6, 7)[2]));
  EXPECT_TRUE(std::isnan(r.p_C(7, 7)[1]));
  const RangeImage clipped = disparity_to_range(d, g, 2.5, 10.0);
  EXPECT_EQ(clipped.valid_count(), 0);
  // The depth alone (what the map takes), bit for bit the range image's Z, on random disparities
  // with invalid ones and a depth window.
  cv::Mat1f random(60, 80);
  cv::RNG rng(7);
  rng.fill(random, cv::RNG::UNIFORM, -5.0, 120.0);
  random(1, 1) = kInf;
  random(2, 2) = std::numeric_limits<float>::quiet_NaN();
  for (const auto& [near, far] : {std::pair{0.0, 1e9}, std::pair{0.5, 3.0}}) {
    const RangeImage full = disparity_to_range(random, g, near, far);
    const cv::Mat1f z = disparity_to_depth(random, g, near, far);
    int same = 0;
    for (int y = 0; y < 60; ++y)
      for (int x = 0; x < 80; ++x) {
        const float a = full.p_C(y, x)[2], b = z(y, x);
        same += std::isnan(a) ? std::isinf(b) : a == b;
      }
    EXPECT_EQ(same, 60 * 80) << near << ":" << far;
  }
}

TEST_F(IoTest, PcdIsOrganizedBinaryWithNaNForInvalid) {
  StereoGeometry g;
  g.left.fx_px = 400;
  g.left.cx_px = 10;
  g.left.cy_px = 5;
  g.baseline_m = 0.2;
  cv::Mat1f d(10, 20, 40.0f);  // Z = 2 m
  d(3, 4) = kInf;
  const auto cloud = to_point_cloud(disparity_to_range(d, g));
  EXPECT_EQ(cloud.width, 20u);
  EXPECT_EQ(cloud.height, 10u);
  EXPECT_FALSE(cloud.is_dense);
  write_pcd_binary(path("c.pcd"), cloud);
  const std::string bytes = read_file(path("c.pcd"));
  EXPECT_NE(bytes.find("DATA binary"), std::string::npos);
  EXPECT_NE(bytes.find("WIDTH 20"), std::string::npos);
  EXPECT_NE(bytes.find("HEIGHT 10"), std::string::npos);
  const auto back = read_pcd(path("c.pcd"));
  ASSERT_EQ(back.size(), 200u);
  EXPECT_EQ(back.height, 10u);
  EXPECT_TRUE(std::isnan(back.at(4, 3).z));
  EXPECT_NEAR(back.at(15, 8).z, 2.0, 1e-6);
  EXPECT_NEAR(back.at(15, 8).x, (15 - 10) * 2.0 / 400, 1e-6);
  EXPECT_THROW(write_pcd_binary(path("c.txt"), cloud), InputError);
  EXPECT_THROW(write_pcd_binary(path("nofolder/c.pcd"), cloud), InputError);
  EXPECT_FALSE(fs::exists(path("nofolder")));
}

// PCL's header reader goes on past DATA: header lines in the binary data replaced the header's
// (a heap overflow in PCL's conversion, a crash in its reader, under ASan; found by fuzzing):
// now named errors before PCL reads.
TEST_F(IoTest, APcdWhoseDataPclReadsAsHeaderIsNamed) {
  for (const std::string name : {"fields_after_data_pcl_reads_as_header.pcd",
                                 "count_zero_after_data_pcl_reads_as_header.pcd"}) {
    const std::string file = std::string(GRIDWALK_SOURCE_DIR) + "/fuzz/regressions/pcd/" + name;
    try {
      read_pcd(file);
      ADD_FAILURE() << name << " read";
    } catch (const InputError& e) {
      const std::string m = e.what();
      std::printf("  %s\n", m.c_str());
      EXPECT_NE(m.find(name), std::string::npos) << m;
      EXPECT_NE(m.find("which PCL reads as a header line"), std::string::npos) << m;
    }
  }
}

TEST_F(IoTest, ImageReaderRejectsNonImages) {
  write_bytes_atomically(path("fake.png"), "this is not a png");
  EXPECT_THROW(read_grey_image(path("fake.png")), InputError);
  EXPECT_THROW(read_grey_image(path("nothing.png")), InputError);
  cv::Mat1b m(4, 5, std::uint8_t{77});
  write_image(path("ok.png"), m);
  const cv::Mat1b back = read_grey_image(path("ok.png"));
  EXPECT_EQ(cv::norm(back, m, cv::NORM_INF), 0.0);
}

TEST_F(IoTest, DisparityPictureIsLightNearAndBlackWhereInvalid) {
  cv::Mat1f d(1, 3);
  d(0, 0) = 10;
  d(0, 1) = 20;
  d(0, 2) = kInf;
  const cv::Mat1b g = disparity_to_grey(d, 10, 20);
  EXPECT_EQ(g(0, 0), 40);
  EXPECT_EQ(g(0, 1), 255);
  EXPECT_EQ(g(0, 2), 0);
}

}  // namespace
}  // namespace gridwalk::stereo

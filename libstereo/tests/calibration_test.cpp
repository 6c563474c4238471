#include "gridwalk/stereo/calibration.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"
#include "gridwalk/stereo/synthetic.hpp"

namespace gridwalk::stereo {
namespace {

namespace fs = std::filesystem;

class CalibrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("gridwalk_calib_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) {
    const std::string p = (dir_ / name).string();
    write_bytes_atomically(p, text);
    return p;
  }
  std::string error_of(const std::string& path) {
    try {
      load_calibration(path);
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  fs::path dir_;
};

TEST_F(CalibrationTest, ReadsMiddleburyCalibTxt) {
  const std::string p =
      write("calib.txt",
            "cam0=[3979.911 0 1244.772; 0 3979.911 1019.507; 0 0 1]\n"
            "cam1=[3979.911 0 1369.115; 0 3979.911 1019.507; 0 0 1]\n"
            "doffs=124.343\nbaseline=193.001\nwidth=2964\nheight=1988\nndisp=270\n");
  const StereoCalibration c = load_calibration(p);
  EXPECT_TRUE(c.rectified);
  EXPECT_EQ(c.image_size, cv::Size(2964, 1988));
  const StereoGeometry g = c.rectified_geometry();
  EXPECT_DOUBLE_EQ(g.left.fx_px, 3979.911);
  EXPECT_NEAR(g.baseline_m, 0.193001, 1e-12);
  EXPECT_NEAR(g.doffs_px, 124.343, 1e-9);
  // Middlebury: Z = baseline * f / (d + doffs).
  EXPECT_NEAR(g.depth_of(100.0), 0.193001 * 3979.911 / (100.0 + 124.343), 1e-12);
  EXPECT_NEAR(g.disparity_of(g.depth_of(57.5)), 57.5, 1e-9);
}

TEST_F(CalibrationTest, YamlRoundTrip) {
  StereoCalibration c;
  c.image_size = cv::Size(640, 480);
  c.K_left = cv::Matx33d(500, 0, 320, 0, 501, 240, 0, 0, 1);
  c.K_right = cv::Matx33d(502, 0, 318, 0, 503, 241, 0, 0, 1);
  c.D_left = {0.01, -0.02, 0.001, 0.002, 0.0};
  c.D_right = {0.02, -0.01, 0.0, 0.0, 0.003};
  cv::Rodrigues(cv::Vec3d(0.01, -0.02, 0.005), c.R);
  c.T = cv::Vec3d(-0.12, 0.001, 0.002);
  const std::string p = (dir_ / "calib.yaml").string();
  save_calibration_yaml(p, c);
  const StereoCalibration r = load_calibration(p);
  EXPECT_EQ(r.image_size, c.image_size);
  EXPECT_LT(cv::norm(cv::Mat(r.K_left), cv::Mat(c.K_left)), 1e-12);
  EXPECT_LT(cv::norm(cv::Mat(r.K_right), cv::Mat(c.K_right)), 1e-12);
  EXPECT_LT(cv::norm(cv::Mat(r.R), cv::Mat(c.R)), 1e-12);
  EXPECT_LT(cv::norm(r.T - c.T), 1e-12);
  ASSERT_EQ(r.D_left.size(), 5u);
  EXPECT_DOUBLE_EQ(r.D_left[1], -0.02);
  EXPECT_FALSE(r.rectified);
}

TEST_F(CalibrationTest, RectificationPutsMatchesOnOneRowAtTheRightDisparity) {
  // A rig with a rotated, distorted right camera. 3D points are projected into the raw images as
  // bright dots; after rectification each dot pair lies on one row, at d = f B / Z.
  StereoCalibration c;
  c.image_size = cv::Size(400, 300);
  c.K_left = cv::Matx33d(350, 0, 200, 0, 350, 150, 0, 0, 1);
  c.K_right = cv::Matx33d(355, 0, 198, 0, 352, 152, 0, 0, 1);
  c.D_left = {-0.05, 0.01, 0, 0, 0};
  c.D_right = {-0.04, 0.008, 0, 0, 0};
  cv::Rodrigues(cv::Vec3d(0.01, 0.03, -0.01), c.R);
  c.T = cv::Vec3d(-0.144, 0.003, 0.001);
  const Rectifier rect(c);
  ASSERT_FALSE(rect.is_identity());
  const std::vector<cv::Point3d> points = {
      {-0.4, -0.2, 3.0}, {0.3, 0.1, 2.0}, {0.0, 0.25, 4.0}, {-0.2, 0.3, 2.5}};
  cv::Mat left_raw(c.image_size, CV_8U, cv::Scalar(0)),
      right_raw(c.image_size, CV_8U, cv::Scalar(0));
  std::vector<cv::Point2d> pl, pr;
  cv::projectPoints(points, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv::Mat(c.K_left),
                    cv::Mat(c.D_left), pl);
  cv::Vec3d rvec;
  cv::Rodrigues(c.R, rvec);
  cv::projectPoints(points, rvec, cv::Vec3d(c.T), cv::Mat(c.K_right), cv::Mat(c.D_right), pr);
  for (size_t i = 0; i < points.size(); ++i) {
    cv::circle(left_raw, cv::Point(cvRound(pl[i].x * 16), cvRound(pl[i].y * 16)), 4 * 16,
               cv::Scalar(255), -1, cv::LINE_AA, 4);
    cv::circle(right_raw, cv::Point(cvRound(pr[i].x * 16), cvRound(pr[i].y * 16)), 4 * 16,
               cv::Scalar(255), -1, cv::LINE_AA, 4);
  }
  cv::Mat left_rect, right_rect;
  ASSERT_TRUE(rect.rectify(left_raw, right_raw, &left_rect, &right_rect));
  auto centroids = [](const cv::Mat& img) {
    cv::Mat labels, stats, cents;
    const int n = cv::connectedComponentsWithStats(img > 40, labels, stats, cents);
    std::vector<cv::Point2d> out;
    for (int i = 1; i < n; ++i) {
      cv::Moments m = cv::moments(img.mul(labels == i) / 255 * 255, false);
      out.emplace_back(m.m10 / m.m00, m.m01 / m.m00);
    }
    return out;
  };
  const std::vector<cv::Point2d> cl = centroids(left_rect), cr = centroids(right_rect);
  ASSERT_EQ(cl.size(), points.size());
  ASSERT_EQ(cr.size(), points.size());
  const StereoGeometry& g = rect.geometry();
  int matched = 0;
  for (const cv::Point2d& a : cl) {
    for (const cv::Point2d& b : cr) {
      if (std::abs(a.y - b.y) > 2.0) continue;
      ++matched;
      EXPECT_NEAR(a.y, b.y, 0.3);
      const double d = a.x - b.x;
      const double z = g.depth_of(d);
      bool near_some_point = false;
      for (const cv::Point3d& p : points) near_some_point |= std::abs(z - p.z) < 0.02 * p.z;
      EXPECT_TRUE(near_some_point) << "depth " << z << " from d = " << d;
    }
  }
  EXPECT_EQ(matched, static_cast<int>(points.size()));
}

TEST_F(CalibrationTest, IdentityRigNeedsNoRemap) {
  const DemoScene scene = make_demo_scene();
  const Rectifier rect(scene.calibration);
  EXPECT_TRUE(rect.is_identity());
  EXPECT_NEAR(rect.geometry().baseline_m, 0.144, 1e-12);
  EXPECT_NEAR(2 * std::atan(0.5 * 472 / rect.geometry().left.fx_px) * 180 / M_PI, 25.4, 1e-9);
}

TEST_F(CalibrationTest, DisparityRangeOfTheDepthRange) {
  StereoGeometry g;
  g.left.fx_px = 1000;
  g.baseline_m = 0.15;
  const DisparityRange r = disparity_range_for_depths(g, 1.0, 10.0);  // 150 px .. 15 px
  EXPECT_EQ(r.min_disparity, 15);
  EXPECT_GE(r.min_disparity + r.num_disparities - 1, 150);
  EXPECT_EQ(r.num_disparities % 16, 0);
  EXPECT_THROW(disparity_range_for_depths(g, 2.0, 1.0), InputError);
  EXPECT_THROW(disparity_range_for_depths(g, 0.0, 1.0), InputError);
}

// The matrix forms a YAML calibration may take (read by yaml-cpp): OpenCV's !!opencv-matrix map,
// nested sequences (rows) and a flat sequence: the same calibration each way, equal to the one
// OpenCV itself wrote; a map whose data does not fill rows x cols is named.
TEST_F(CalibrationTest, YamlMatricesAsOpenCvMapsOrSequences) {
  StereoCalibration c;
  c.image_size = cv::Size(640, 480);
  c.K_left = cv::Matx33d(500, 0, 320.5, 0, 501, 240.25, 0, 0, 1);
  c.K_right = c.K_left;
  c.D_left = {0.01, -0.02, 0.001, 0.002, 0.0};
  c.D_right = c.D_left;
  c.T = cv::Vec3d(-0.12, 0, 0);
  const std::string written = (dir_ / "opencv.yaml").string();
  save_calibration_yaml(written, c);
  const std::string common =
      "image_width: 640\nimage_height: 480\nD1: [0.01, -0.02, 0.001, 0.002, 0.0]\n"
      "D2: [0.01, -0.02, 0.001, 0.002, 0.0]\nR: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"
      "T: [-0.12, 0, 0]\n";
  const std::string nested =
      write("nested.yaml", "%YAML:1.0\n" + common +
                               "K1: [[500, 0, 320.5], [0, 501, 240.25], [0, 0, 1]]\n"
                               "K2: [[500, 0, 320.5], [0, 501, 240.25], [0, 0, 1]]\n");
  const std::string flat = write("flat.yaml", common +
                                                  "K1: [500, 0, 320.5, 0, 501, 240.25, 0, 0, 1]\n"
                                                  "K2: !!opencv-matrix\n  rows: 3\n  cols: 3\n"
                                                  "  dt: d\n  data: [500, 0, 320.5, 0, 501, "
                                                  "240.25, 0, 0, 1]\n");
  for (const std::string& p : {written, nested, flat}) {
    const StereoCalibration r = load_calibration(p);
    EXPECT_EQ(r.image_size, c.image_size) << p;
    EXPECT_LT(cv::norm(cv::Mat(r.K_left), cv::Mat(c.K_left)), 1e-12) << p;
    EXPECT_LT(cv::norm(cv::Mat(r.K_right), cv::Mat(c.K_right)), 1e-12) << p;
    EXPECT_LT(cv::norm(cv::Mat(r.R), cv::Mat(cv::Matx33d::eye())), 1e-12) << p;
    EXPECT_LT(cv::norm(r.T - c.T), 1e-12) << p;
    ASSERT_EQ(r.D_right.size(), 5u) << p;
    EXPECT_DOUBLE_EQ(r.D_right[3], 0.002) << p;
  }
  const std::string short_data =
      error_of(write("short.yaml", common + "K1: !!opencv-matrix\n  rows: 3\n  cols: 3\n"
                                            "  data: [1, 2, 3]\nK2: [[1, 0, 0], [0, 1, 0], "
                                            "[0, 0, 1]]\n"));
  EXPECT_NE(short_data.find("K1 = 3 values for 3x3"), std::string::npos) << short_data;
  const std::string ragged = error_of(write(
      "ragged.yaml", common + "K1: [[1, 0], [0, 1, 0]]\nK2: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]\n"));
  EXPECT_NE(ragged.find("K1 = rows of unequal length"), std::string::npos) << ragged;
}

TEST_F(CalibrationTest, ErrorsNameTheFileAndTheKey) {
  std::string m = error_of((dir_ / "missing.yaml").string());
  EXPECT_NE(m.find("missing.yaml"), std::string::npos) << m;
  m = error_of(write("empty.yaml", ""));
  EXPECT_NE(m.find("empty"), std::string::npos) << m;
  m = error_of(write("garbage.yaml", "\x01\x02 not a calibration [[["));
  EXPECT_NE(m.find("garbage.yaml"), std::string::npos) << m;
  m = error_of(
      write("nok.yaml",
            "%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\nR: !!opencv-matrix\n   rows: 3\n "
            "  cols: 3\n   dt: d\n   data: [1,0,0,0,1,0,0,0,1]\nT: [-0.1, 0, 0]\n"));
  EXPECT_NE(m.find("K1 = missing"), std::string::npos) << m;
  m = error_of(write("nan.txt",
                     "cam0=[nan 0 1; 0 1 1; 0 0 1]\ncam1=[1 0 1; 0 1 1; 0 0 "
                     "1]\nbaseline=100\nwidth=10\nheight=10\n"));
  EXPECT_NE(m.find("nan.txt"), std::string::npos) << m;
  m = error_of(write("nobase.txt",
                     "cam0=[1 0 1; 0 1 1; 0 0 1]\ncam1=[1 0 1; 0 1 1; 0 0 "
                     "1]\nbaseline=-5\nwidth=10\nheight=10\n"));
  EXPECT_NE(m.find("baseline = -5"), std::string::npos) << m;
}

}  // namespace
}  // namespace gridwalk::stereo

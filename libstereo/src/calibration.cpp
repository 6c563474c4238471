#include "gridwalk/stereo/calibration.hpp"

#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "gridwalk/core/atomic_file.hpp"
#include "gridwalk/core/error.hpp"

namespace gridwalk::stereo {
namespace {

bool all_finite(const cv::Matx33d& m) {
  for (int i = 0; i < 9; ++i) {
    if (!std::isfinite(m.val[i])) return false;
  }
  return true;
}

// Parses "[a b c; d e f; g h i]".
bool parse_matrix3(const std::string& text, cv::Matx33d* out) {
  std::string s = text;
  for (char& c : s) {
    if (c == '[' || c == ']' || c == ';' || c == ',') c = ' ';
  }
  std::istringstream in(s);
  for (int i = 0; i < 9; ++i) {
    if (!(in >> out->val[i])) return false;
  }
  std::string rest;
  return !(in >> rest);
}

bool parse_double(const std::string& text, double* out) {
  std::istringstream in(text);
  if (!(in >> *out)) return false;
  std::string rest;
  return !(in >> rest);
}

StereoCalibration load_middlebury(const std::string& path, const std::string& text) {
  std::map<std::string, std::string> kv;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq == std::string::npos) continue;
    std::string key = line.substr(0, eq);
    key.erase(0, key.find_first_not_of(" \t"));
    key.erase(key.find_last_not_of(" \t\r") + 1);
    kv[key] = line.substr(eq + 1);
  }
  FieldErrors e;
  StereoCalibration c;
  c.rectified = true;
  auto need = [&](const std::string& key) -> const std::string* {
    auto it = kv.find(key);
    if (it == kv.end()) {
      e.add(key, "missing", "a value");
      return nullptr;
    }
    return &it->second;
  };
  if (const std::string* v = need("cam0"); v && !parse_matrix3(*v, &c.K_left))
    e.add("cam0", *v, "[f 0 cx; 0 f cy; 0 0 1]");
  if (const std::string* v = need("cam1"); v && !parse_matrix3(*v, &c.K_right))
    e.add("cam1", *v, "[f 0 cx; 0 f cy; 0 0 1]");
  double baseline_mm = 0, width = 0, height = 0, doffs = 0;
  if (const std::string* v = need("baseline");
      v && (!parse_double(*v, &baseline_mm) || !(baseline_mm > 0) || !std::isfinite(baseline_mm))) {
    e.add("baseline", *v, "a positive number of millimetres");
  }
  if (const std::string* v = need("width");
      v && (!parse_double(*v, &width) || width < 1 || width > 1e5))
    e.add("width", *v, "a positive integer");
  if (const std::string* v = need("height");
      v && (!parse_double(*v, &height) || height < 1 || height > 1e5))
    e.add("height", *v, "a positive integer");
  if (auto it = kv.find("doffs");
      it != kv.end() && (!parse_double(it->second, &doffs) || !std::isfinite(doffs))) {
    e.add("doffs", it->second, "a number");
  }
  e.throw_if_any("bad Middlebury calibration " + path);
  if (!all_finite(c.K_left) || !all_finite(c.K_right) || !(c.K_left(0, 0) > 0)) {
    throw InputError("bad Middlebury calibration " + path +
                     ": cam0 focal length must be positive and finite");
  }
  c.image_size = cv::Size(static_cast<int>(width), static_cast<int>(height));
  c.T = cv::Vec3d(-baseline_mm / 1000.0, 0, 0);
  if (std::abs(c.K_right(0, 2) - c.K_left(0, 2) - doffs) > 1e-6 && kv.count("doffs")) {
    // Keep the file's doffs as authoritative.
    c.K_right(0, 2) = c.K_left(0, 2) + doffs;
  }
  return c;
}

cv::Mat read_node_matrix(const cv::FileStorage& fs, const std::string& key, FieldErrors* e) {
  cv::FileNode node = fs[key];
  if (node.empty()) return cv::Mat();
  // OpenCV allocates rows x cols before reading the data: refuse sizes no calibration has.
  if (node.isMap()) {
    for (const char* dim : {"rows", "cols"}) {
      const cv::FileNode d = node[dim];
      if (d.empty()) continue;
      const double v = d.isInt() || d.isReal() ? static_cast<double>(d) : -1.0;
      if (!(v >= 0 && v <= 16)) {
        e->add(key + "." + dim, d.isString() ? d.string() : format_number(v), "0 to 16");
        return cv::Mat();
      }
    }
  }
  cv::Mat m;
  try {
    node >> m;
  } catch (const cv::Exception&) {
    e->add(key, "unreadable", "an OpenCV matrix");
    return cv::Mat();
  }
  if (m.empty()) {
    // Plain sequences are accepted too.
    std::vector<double> v;
    try {
      node >> v;
    } catch (const cv::Exception&) {
    }
    if (!v.empty()) m = cv::Mat(v, true).reshape(1, 1);
  }
  if (!m.empty()) m.convertTo(m, CV_64F);
  return m;
}

bool finite_mat(const cv::Mat& m) { return cv::checkRange(m); }

// Where a calibration's fields come from: OpenCV's FileStorage (XML) or yaml-cpp (YAML).
struct CalibrationFields {
  std::function<bool(const std::string&)> has;
  std::function<double(const std::string&)> number;                 // NaN where it is not one
  std::function<cv::Mat(const std::string&, FieldErrors*)> matrix;  // empty where absent
};

bool size_of(double v, int* out) {
  if (!(v >= 1 && v <= 65536) || v != std::floor(v)) return false;
  *out = static_cast<int>(v);
  return true;
}

StereoCalibration calibration_from(const CalibrationFields& f, const std::string& path);

StereoCalibration load_opencv(const std::string& path) {
  cv::FileStorage fs;
  try {
    fs.open(path, cv::FileStorage::READ);
  } catch (const cv::Exception& ex) {
    throw InputError("cannot parse calibration " + path + ": " + ex.err);
  }
  if (!fs.isOpened())
    throw InputError("cannot parse calibration " + path +
                     " (not OpenCV YAML/XML nor Middlebury calib.txt)");
  CalibrationFields f;
  f.has = [&](const std::string& k) { return !fs[k].empty(); };
  f.number = [&](const std::string& k) {
    const cv::FileNode n = fs[k];
    return n.isInt() || n.isReal() ? n.real() : std::numeric_limits<double>::quiet_NaN();
  };
  f.matrix = [&](const std::string& k, FieldErrors* e) { return read_node_matrix(fs, k, e); };
  return calibration_from(f, path);
}

// A YAML node as a matrix: OpenCV's !!opencv-matrix map (rows, cols, data), a sequence of
// numbers (one row) or of sequences (rows).
cv::Mat yaml_matrix(const YAML::Node& node, const std::string& key, FieldErrors* e) {
  auto numbers = [&](const YAML::Node& seq, std::vector<double>* out) {
    for (const YAML::Node& v : seq) {
      if (!v.IsScalar()) return false;
      try {
        out->push_back(v.as<double>());
      } catch (const YAML::Exception&) {
        return false;
      }
    }
    return true;
  };
  std::vector<double> data;
  int rows = 0, cols = 0;
  if (node.IsMap()) {
    const YAML::Node d = node["data"];
    if (!d || !d.IsSequence() || !numbers(d, &data)) {
      e->add(key + ".data", "unreadable", "a sequence of numbers");
      return cv::Mat();
    }
    for (const char* dim : {"rows", "cols"}) {
      const YAML::Node n = node[dim];
      double v = -1;
      try {
        v = n ? n.as<double>() : -1;
      } catch (const YAML::Exception&) {
      }
      if (n && !(v >= 0 && v <= 16 && v == std::floor(v))) {
        e->add(key + "." + dim, n.IsScalar() ? n.Scalar() : "not a number", "0 to 16");
        return cv::Mat();
      }
      (dim[0] == 'r' ? rows : cols) = n ? static_cast<int>(v) : 0;
    }
    if (rows == 0 && cols == 0) {
      rows = 1;
      cols = static_cast<int>(data.size());
    }
    if (static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols) != data.size()) {
      e->add(key,
             std::to_string(data.size()) + " values for " + std::to_string(rows) + "x" +
                 std::to_string(cols),
             "rows x cols values");
      return cv::Mat();
    }
  } else if (node.IsSequence()) {
    rows = 0;
    for (const YAML::Node& row : node) {
      if (row.IsSequence()) {
        std::vector<double> r;
        if (!numbers(row, &r) || (cols && static_cast<int>(r.size()) != cols) || r.empty()) {
          e->add(key, "rows of unequal length or not numbers", "a matrix");
          return cv::Mat();
        }
        cols = static_cast<int>(r.size());
        data.insert(data.end(), r.begin(), r.end());
        ++rows;
      } else {
        if (rows > 0 || !numbers(node, &data)) {
          e->add(key, "not numbers", "a matrix");
          return cv::Mat();
        }
        rows = 1;
        cols = static_cast<int>(data.size());
        break;
      }
    }
  } else {
    e->add(key, "unreadable", "an OpenCV matrix");
    return cv::Mat();
  }
  if (data.empty()) return cv::Mat();
  return cv::Mat(data, true).reshape(1, rows);
}

StereoCalibration load_yaml(const YAML::Node& root, const std::string& path) {
  if (!root.IsMap())
    throw InputError("cannot parse calibration " + path + ": not a YAML mapping of fields");
  CalibrationFields f;
  f.has = [&](const std::string& k) { return static_cast<bool>(root[k]); };
  f.number = [&](const std::string& k) {
    const YAML::Node n = root[k];
    try {
      if (n && n.IsScalar()) return n.as<double>();
    } catch (const YAML::Exception&) {
    }
    return std::numeric_limits<double>::quiet_NaN();
  };
  f.matrix = [&](const std::string& k, FieldErrors* e) {
    const YAML::Node n = root[k];
    return n ? yaml_matrix(n, k, e) : cv::Mat();
  };
  return calibration_from(f, path);
}

StereoCalibration calibration_from(const CalibrationFields& f, const std::string& path) {
  FieldErrors e;
  StereoCalibration c;
  int width = 0, height = 0;
  if (!f.has("image_width"))
    e.add("image_width", "missing", "a positive integer");
  else if (!size_of(f.number("image_width"), &width))
    e.add("image_width", format_number(f.number("image_width")), "an integer from 1 to 65536");
  if (!f.has("image_height"))
    e.add("image_height", "missing", "a positive integer");
  else if (!size_of(f.number("image_height"), &height))
    e.add("image_height", format_number(f.number("image_height")), "an integer from 1 to 65536");
  auto matrix3 = [&](const std::string& key, const std::string& alias, cv::Matx33d* out,
                     bool required) {
    cv::Mat m = f.matrix(key, &e);
    std::string used = key;
    if (m.empty() && !alias.empty()) {
      m = f.matrix(alias, &e);
      used = alias;
    }
    if (m.empty()) {
      if (required) e.add(key, "missing", "a 3x3 matrix");
      return;
    }
    if (m.total() != 9) {
      e.add(used, std::to_string(m.rows) + "x" + std::to_string(m.cols) + " matrix", "3x3");
      return;
    }
    if (!finite_mat(m)) {
      e.add(used, "non-finite values", "finite numbers");
      return;
    }
    m = m.reshape(1, 3);
    for (int i = 0; i < 9; ++i) out->val[i] = m.at<double>(i / 3, i % 3);
  };
  auto distortion = [&](const std::string& key, std::vector<double>* out) {
    cv::Mat m = f.matrix(key, &e);
    if (m.empty()) return;
    const size_t nd = m.total();
    if (nd != 4 && nd != 5 && nd != 8 && nd != 12 && nd != 14) {
      e.add(key, std::to_string(nd) + " coefficients", "4, 5, 8, 12 or 14");
      return;
    }
    if (!finite_mat(m)) {
      e.add(key, "non-finite values", "finite numbers");
      return;
    }
    m = m.reshape(1, 1);
    out->assign(m.ptr<double>(), m.ptr<double>() + nd);
  };
  matrix3("K1", "M1", &c.K_left, true);
  matrix3("K2", "M2", &c.K_right, true);
  distortion("D1", &c.D_left);
  distortion("D2", &c.D_right);
  matrix3("R", "", &c.R, true);
  cv::Mat T = f.matrix("T", &e);
  if (T.empty()) {
    e.add("T", "missing", "a 3-vector in metres");
  } else if (T.total() != 3) {
    e.add("T", std::to_string(T.total()) + " values", "3");
  } else if (!finite_mat(T)) {
    e.add("T", "non-finite values", "finite numbers");
  } else {
    T = T.reshape(1, 3);
    c.T = cv::Vec3d(T.at<double>(0), T.at<double>(1), T.at<double>(2));
  }
  e.throw_if_any("bad calibration " + path);
  c.image_size = cv::Size(width, height);
  if (cv::norm(c.T) <= 0)
    throw InputError("bad calibration " + path + ": T = [0, 0, 0] (expected a non-zero baseline)");
  if (!(c.K_left(0, 0) > 0) || !(c.K_left(1, 1) > 0) || !(c.K_right(0, 0) > 0) ||
      !(c.K_right(1, 1) > 0)) {
    throw InputError("bad calibration " + path + ": K1/K2 focal lengths must be positive");
  }
  return c;
}

}  // namespace

StereoGeometry StereoCalibration::rectified_geometry() const { return Rectifier(*this).geometry(); }

DisparityRange disparity_range_for_depths(const StereoGeometry& g, double z_near_m,
                                          double z_far_m) {
  if (!(z_near_m > 0) || !(z_far_m > z_near_m) || !std::isfinite(z_far_m)) {
    throw InputError("depth range " + format_number(z_near_m) + ":" + format_number(z_far_m) +
                     " (expected 0 < near < far)");
  }
  if (!(g.left.fx_px > 0) || !(g.baseline_m > 0))
    throw InputError("calibration has no focal length or baseline");
  const int d_lo = static_cast<int>(std::floor(g.disparity_of(z_far_m)));
  const int d_hi = static_cast<int>(std::ceil(g.disparity_of(z_near_m)));
  DisparityRange r;
  r.min_disparity = d_lo;
  r.num_disparities = (d_hi - d_lo + 1 + 15) / 16 * 16;
  return r;
}

StereoCalibration load_calibration(const std::string& path) {
  const std::string text = read_file(path);
  if (text.empty()) throw InputError("calibration file is empty: " + path);
  // Both formats are ASCII text; OpenCV's YAML parser can hang on NUL, other control bytes and
  // bytes above 127 (found by fuzzing).
  for (std::size_t i = 0; i < text.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(text[i]);
    if ((c < 0x20 && c != '\n' && c != '\r' && c != '\t') || c > 0x7e)
      throw InputError("calibration " + path + " is not ASCII text (byte " + std::to_string(c) +
                       " at offset " + std::to_string(i) + ")");
  }
  if (text.find("cam0") != std::string::npos && text.find("baseline") != std::string::npos &&
      text.find("%YAML") == std::string::npos && text.find("<?xml") == std::string::npos) {
    return load_middlebury(path, text);
  }
  // OpenCV's YAML parser also loops forever on some malformed documents (found by fuzzing: a
  // 105-byte file): a YAML file must first be YAML to yaml-cpp (OpenCV's "%YAML:1.0" line, not
  // YAML's own directive syntax, set aside).
  // So a YAML file is read by yaml-cpp alone (OpenCV's "%YAML:1.0" line, not YAML's own
  // directive syntax, set aside; its !!opencv-matrix maps read here), XML by OpenCV.
  if (text.find("<?xml") == std::string::npos &&
      text.find("<opencv_storage") == std::string::npos) {
    std::string body = text;
    if (body.rfind("%YAML", 0) == 0) body = body.substr(std::min(body.size(), body.find('\n')));
    YAML::Node root;
    try {
      root = YAML::Load(body);
    } catch (const YAML::Exception& ex) {
      throw InputError("cannot parse calibration " + path + ": not YAML (line " +
                       std::to_string(ex.mark.line + 1) + ": " + ex.msg + ")");
    }
    return load_yaml(root, path);
  }
  try {
    return load_opencv(path);
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {  // OpenCV's parser throws more than cv::Exception
    throw InputError("cannot parse calibration " + path + ": " + e.what());
  }
}

void save_calibration_yaml(const std::string& path, const StereoCalibration& c) {
  write_file_atomically(path, [&](const std::string& tmp) {
    cv::FileStorage fs(tmp, cv::FileStorage::WRITE | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) return false;
    fs << "image_width" << c.image_size.width << "image_height" << c.image_size.height;
    fs << "K1" << cv::Mat(c.K_left) << "D1"
       << cv::Mat(c.D_left.empty() ? std::vector<double>(5, 0.0) : c.D_left).reshape(1, 1);
    fs << "K2" << cv::Mat(c.K_right) << "D2"
       << cv::Mat(c.D_right.empty() ? std::vector<double>(5, 0.0) : c.D_right).reshape(1, 1);
    fs << "R" << cv::Mat(c.R) << "T" << cv::Mat(c.T);
    fs.release();
    return true;
  });
}

namespace {
bool is_identity_rig(const StereoCalibration& c) {
  auto zero = [](const std::vector<double>& d) {
    for (double v : d) {
      if (v != 0) return false;
    }
    return true;
  };
  if (c.rectified) return true;
  const bool same_k = c.K_left(0, 0) == c.K_right(0, 0) && c.K_left(1, 1) == c.K_right(1, 1) &&
                      c.K_left(1, 2) == c.K_right(1, 2) && c.K_left(0, 1) == 0 &&
                      c.K_right(0, 1) == 0;
  const bool horizontal = c.T[1] == 0 && c.T[2] == 0 && c.T[0] < 0;
  return same_k && horizontal && zero(c.D_left) && zero(c.D_right) &&
         cv::norm(cv::Mat(c.R), cv::Mat(cv::Matx33d::eye())) == 0;
}

// A rectified camera: square pixels of focal f, principal point (cx, cy).
PinholeCamera pinhole(double f, double cx, double cy, const cv::Size& size) {
  PinholeCamera p;
  p.fx_px = p.fy_px = f;
  p.cx_px = cx;
  p.cy_px = cy;
  p.width_px = size.width;
  p.height_px = size.height;
  return p;
}
}  // namespace

Rectifier::Rectifier(const StereoCalibration& calibration) {
  if (calibration.image_size.width < 1 || calibration.image_size.height < 1) {
    throw InputError("calibration image size is empty");
  }
  if (!(cv::norm(calibration.T) > 0)) throw InputError("calibration baseline is zero");
  if (std::abs(cv::determinant(cv::Mat(calibration.K_left))) < 1e-12 ||
      std::abs(cv::determinant(cv::Mat(calibration.K_right))) < 1e-12) {
    throw InputError("calibration camera matrix is singular");
  }
  identity_ = is_identity_rig(calibration);
  if (identity_) {
    geometry_.left = pinhole(calibration.K_left(0, 0), calibration.K_left(0, 2),
                             calibration.K_left(1, 2), calibration.image_size);
    geometry_.baseline_m = cv::norm(calibration.T);
    geometry_.doffs_px = calibration.K_right(0, 2) - calibration.K_left(0, 2);
    return;
  }
  cv::Mat R1, R2, P1, P2, Q;
  const StereoCalibration& c = calibration;
  cv::stereoRectify(cv::Mat(c.K_left), cv::Mat(c.D_left), cv::Mat(c.K_right), cv::Mat(c.D_right),
                    c.image_size, cv::Mat(c.R), cv::Mat(c.T), R1, R2, P1, P2, Q,
                    cv::CALIB_ZERO_DISPARITY, 0);
  if (std::abs(P2.at<double>(1, 3)) > std::abs(P2.at<double>(0, 3))) {
    throw InputError("calibration describes a vertical rig (T = [" + format_number(c.T[0]) + ", " +
                     format_number(c.T[1]) + ", " + format_number(c.T[2]) +
                     "]); expected a horizontal one");
  }
  R_rect_raw_ = cv::Matx33d(R1);
  cv::initUndistortRectifyMap(cv::Mat(c.K_left), cv::Mat(c.D_left), R1, P1, c.image_size, CV_32FC1,
                              map_left_x_, map_left_y_);
  cv::initUndistortRectifyMap(cv::Mat(c.K_right), cv::Mat(c.D_right), R2, P2, c.image_size,
                              CV_32FC1, map_right_x_, map_right_y_);
  geometry_.left =
      pinhole(P1.at<double>(0, 0), P1.at<double>(0, 2), P1.at<double>(1, 2), c.image_size);
  geometry_.baseline_m = cv::norm(c.T);
  geometry_.doffs_px = P2.at<double>(0, 2) - P1.at<double>(0, 2);
}

bool Rectifier::rectify(const cv::Mat& left, const cv::Mat& right, cv::Mat* left_out,
                        cv::Mat* right_out) const {
  if (left.size() != image_size(geometry_) || right.size() != image_size(geometry_)) return false;
  if (identity_) {
    *left_out = left;
    *right_out = right;
    return true;
  }
  cv::remap(left, *left_out, map_left_x_, map_left_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  cv::remap(right, *right_out, map_right_x_, map_right_y_, cv::INTER_LINEAR, cv::BORDER_CONSTANT);
  return true;
}

}  // namespace gridwalk::stereo

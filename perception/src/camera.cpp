// Pinhole model, intrinsics files (yaml-cpp reads YAML and JSON; OpenCV's cv::FileStorage its own
// %YAML:1.0 calibration files), intrinsics estimation and camera resection.
#include "raygrasp/perception/camera.hpp"

#include <yaml-cpp/yaml.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <sstream>
#include <vector>

#include "raygrasp/geometry/error.hpp"

namespace raygrasp {

bool CameraIntrinsics::project(const Eigen::Vector3d& p_S, double* u, double* v) const {
  if (!(p_S.z() > 1e-9)) return false;
  *u = fx * p_S.x() / p_S.z() + cx;
  *v = fy * p_S.y() / p_S.z() + cy;
  return true;
}

Eigen::Vector3d CameraIntrinsics::rayDirection(double u, double v) const {
  return Eigen::Vector3d((u - cx) / fx, (v - cy) / fy, 1.0).normalized();
}

bool CameraIntrinsics::distorted() const {
  return std::any_of(distortion.begin(), distortion.end(), [](double d) { return d != 0.0; });
}

std::vector<std::uint16_t> undistortDepthImage(const std::vector<std::uint16_t>& depth, int width, int height,
                                               const CameraIntrinsics& k) {
  if (!k.distorted()) return depth;
  if (width <= 0 || height <= 0 || depth.size() != static_cast<std::size_t>(width) * height)
    throw std::invalid_argument("undistortDepthImage: depth size does not match width x height");
  const cv::Matx33d K(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const cv::Mat D(1, static_cast<int>(k.distortion.size()), CV_64F, const_cast<double*>(k.distortion.data()));
  std::vector<std::uint16_t> out(depth.size(), 0);
  try {
    cv::Mat map_x, map_y;
    // The output camera is the input's pinhole part (same K, no rectifying rotation): for each output
    // pixel the maps hold where its ray lands in the recorded, distorted image.
    if (k.distortion_model == DistortionModel::kEquidistant)
      cv::fisheye::initUndistortRectifyMap(K, D, cv::Matx33d::eye(), K, cv::Size(width, height), CV_32FC1, map_x,
                                           map_y);
    else
      cv::initUndistortRectifyMap(K, D, cv::Matx33d::eye(), K, cv::Size(width, height), CV_32FC1, map_x, map_y);
    const cv::Mat in(height, width, CV_16UC1, const_cast<std::uint16_t*>(depth.data()));
    cv::Mat out_mat(height, width, CV_16UC1, out.data());
    cv::remap(in, out_mat, map_x, map_y, cv::INTER_NEAREST, cv::BORDER_CONSTANT, cv::Scalar(0));
  } catch (const cv::Exception& e) {
    // OpenCV's own failures (its maps take 8 bytes a pixel) are the input's: too large an image.
    throw InputError("depth image undistortion failed (" + e.msg + ")");
  }
  return out;
}

namespace {
double positiveNumber(const YAML::Node& node, const std::string& key, const std::string& path) {
  double value = 0.0;
  try {
    value = node.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(path + ": intrinsics key '" + key + "' is not a number");
  }
  if (!std::isfinite(value)) throw InputError(path + ": intrinsics key '" + key + "' is not finite");
  return value;
}

// The distortion coefficients and their model, checked: every coefficient finite, a count the
// model has (OpenCV: 4, 5, 8, 12 or 14 for the radial-tangential model, 4 for the fisheye).
void setDistortion(const std::vector<double>& d, const std::string& model_name, const std::string& path,
                   CameraIntrinsics* k) {
  for (std::size_t i = 0; i < d.size(); ++i)
    if (!std::isfinite(d[i]))
      throw InputError(path + ": distortion coefficient " + std::to_string(i) + " is not finite");
  std::string model = model_name;
  std::transform(model.begin(), model.end(), model.begin(), [](unsigned char c) { return std::tolower(c); });
  if (model.empty() || model == "plumb_bob" || model == "rational_polynomial" || model == "radtan" ||
      model == "radial-tangential") {
    k->distortion_model = DistortionModel::kRadialTangential;
  } else if (model == "equidistant" || model == "fisheye" || model == "kannala_brandt") {
    k->distortion_model = DistortionModel::kEquidistant;
  } else {
    throw InputError(path + ": unknown distortion_model '" + model_name +
                     "' (plumb_bob, rational_polynomial or equidistant)");
  }
  const bool any = std::any_of(d.begin(), d.end(), [](double x) { return x != 0.0; });
  if (any) {
    const std::size_t n = d.size();
    const bool count_ok = k->distortion_model == DistortionModel::kEquidistant
                              ? n == 4
                              : (n == 4 || n == 5 || n == 8 || n == 12 || n == 14);
    if (!count_ok)
      throw InputError(path + ": " + std::to_string(n) + " distortion coefficients do not fit the " +
                       (k->distortion_model == DistortionModel::kEquidistant ? "equidistant model (4: k1 k2 k3 k4)"
                                                                             : "radial-tangential model (4, 5, 8, 12 "
                                                                               "or 14: k1 k2 p1 p2 [k3 ...])"));
  }
  k->distortion = any ? d : std::vector<double>{};
}

// OpenCV's calibration output (cv::FileStorage, %YAML:1.0): camera_matrix (3x3),
// distortion_coefficients, image_width, image_height.
CameraIntrinsics loadOpenCvIntrinsics(const std::string& path) {
  cv::Mat K, D;
  int width = 0, height = 0;
  std::string model;
  try {
    cv::FileStorage fs(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML);
    if (!fs.isOpened()) throw InputError(path + ": cannot open intrinsics file");
    fs["camera_matrix"] >> K;
    fs["distortion_coefficients"] >> D;
    if (!fs["image_width"].empty()) fs["image_width"] >> width;
    if (!fs["image_height"].empty()) fs["image_height"] >> height;
    if (!fs["distortion_model"].empty()) fs["distortion_model"] >> model;
  } catch (const cv::Exception& e) {
    throw InputError(path + ": not a valid OpenCV calibration file (" + e.msg + ")");
  }
  if (K.empty()) throw InputError(path + ": OpenCV calibration file has no camera_matrix");
  if (K.rows != 3 || K.cols != 3 || K.channels() != 1) throw InputError(path + ": camera_matrix must be a 3x3 matrix");
  K.convertTo(K, CV_64F);
  std::vector<double> d;
  if (!D.empty()) {
    D.convertTo(D, CV_64F);
    d.assign(D.begin<double>(), D.end<double>());
  }
  CameraIntrinsics k;
  setDistortion(d, model, path, &k);
  k.fx = K.at<double>(0, 0);
  k.fy = K.at<double>(1, 1);
  k.cx = K.at<double>(0, 2);
  k.cy = K.at<double>(1, 2);
  k.width = width;
  k.height = height;
  if (!std::isfinite(k.fx + k.fy + k.cx + k.cy)) throw InputError(path + ": camera_matrix is not finite");
  if (!(k.fx > 0 && k.fy > 0)) throw InputError(path + ": focal lengths fx, fy must be > 0");
  if (k.width < 0 || k.height < 0) throw InputError(path + ": image_width/image_height must be >= 0");
  return k;
}

bool isOpenCvYaml(const std::string& path) {
  std::ifstream in(path);
  std::string first;
  std::getline(in, first);
  return first.rfind("%YAML:1.", 0) == 0 || first.rfind("%YAML 1.0", 0) == 0;
}

std::vector<double> numbers(const YAML::Node& seq, const std::string& key, const std::string& path) {
  std::vector<double> v;
  if (!seq.IsSequence()) throw InputError(path + ": intrinsics key '" + key + "' must be a list of numbers");
  for (std::size_t i = 0; i < seq.size(); ++i) v.push_back(positiveNumber(seq[i], key, path));
  return v;
}
}  // namespace

CameraIntrinsics loadIntrinsics(const std::string& path) {
  if (isOpenCvYaml(path)) return loadOpenCvIntrinsics(path);
  YAML::Node loaded;
  try {
    loaded = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path + ": cannot open intrinsics file");
  } catch (const YAML::Exception& e) {
    throw InputError(path + ": not valid YAML/JSON intrinsics (" + std::string(e.what()) + ")");
  }
  const YAML::Node& root = loaded;  // const: operator[] must not insert keys
  if (!root.IsMap()) throw InputError(path + ": expected a map with fx, fy, cx, cy");
  CameraIntrinsics k;
  k.width = 0;
  k.height = 0;
  YAML::Node matrix;
  bool has_matrix = false;
  if (root["K"]) {
    matrix = root["K"];
    has_matrix = true;
  } else if (root["camera_matrix"] && root["camera_matrix"]["data"]) {
    matrix = root["camera_matrix"]["data"];
    has_matrix = true;
  }
  if (has_matrix) {
    if (!matrix.IsSequence() || matrix.size() != 9)
      throw InputError(path + ": camera matrix must have 9 entries (3x3 row-major)");
    k.fx = positiveNumber(matrix[0], "K[0]", path);
    k.cx = positiveNumber(matrix[2], "K[2]", path);
    k.fy = positiveNumber(matrix[4], "K[4]", path);
    k.cy = positiveNumber(matrix[5], "K[5]", path);
  } else {
    for (const char* key : {"fx", "fy", "cx", "cy"})
      if (!root[key]) throw InputError(path + ": intrinsics key '" + std::string(key) + "' is missing");
    k.fx = positiveNumber(root["fx"], "fx", path);
    k.fy = positiveNumber(root["fy"], "fy", path);
    k.cx = positiveNumber(root["cx"], "cx", path);
    k.cy = positiveNumber(root["cy"], "cy", path);
  }
  // ROS camera_info: D and distortion_model; ROS calibration YAML: distortion_coefficients.data.
  std::string model;
  if (root["distortion_model"]) {
    try {
      model = root["distortion_model"].as<std::string>();
    } catch (const YAML::Exception&) {
      throw InputError(path + ": intrinsics key 'distortion_model' is not a name");
    }
  }
  if (root["D"])
    setDistortion(numbers(root["D"], "D (distortion)", path), model, path, &k);
  else if (root["distortion_coefficients"] && root["distortion_coefficients"]["data"])
    setDistortion(numbers(root["distortion_coefficients"]["data"], "distortion_coefficients", path), model, path, &k);
  else
    setDistortion({}, model, path, &k);
  const char* wkey = root["width"] ? "width" : (root["image_width"] ? "image_width" : nullptr);
  const char* hkey = root["height"] ? "height" : (root["image_height"] ? "image_height" : nullptr);
  if (wkey) k.width = static_cast<int>(positiveNumber(root[wkey], wkey, path));
  if (hkey) k.height = static_cast<int>(positiveNumber(root[hkey], hkey, path));
  if (!(k.fx > 0 && k.fy > 0)) throw InputError(path + ": focal lengths fx, fy must be > 0");
  if (k.width < 0 || k.height < 0) throw InputError(path + ": width/height must be >= 0");
  return k;
}

bool estimateIntrinsics(const PointCloud& cloud, CameraIntrinsics* intrinsics, double max_rms_px) {
  if (!cloud.organized() || cloud.width <= 0) return false;
  // Points in the sensor frame: p_S = R^T (p - origin).
  const Eigen::Matrix3d R_T = cloud.sensor_orientation.normalized().toRotationMatrix().transpose();
  // u = fx * (x/z) + cx is linear in (fx, cx); same for v. Subsample for speed.
  Eigen::Matrix2d Au = Eigen::Matrix2d::Zero(), Av = Eigen::Matrix2d::Zero();
  Eigen::Vector2d bu = Eigen::Vector2d::Zero(), bv = Eigen::Vector2d::Zero();
  int n = 0;
  const int step = std::max<int>(1, static_cast<int>(cloud.size() / 20000));
  for (std::size_t i = 0; i < cloud.size(); i += step) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const Eigen::Vector3d s = R_T * (p.cast<double>() - cloud.sensor_origin);
    if (s.z() <= 1e-6) continue;
    const double u = static_cast<double>(i % cloud.width), v = static_cast<double>(i / cloud.width);
    const Eigen::Vector2d xu(s.x() / s.z(), 1.0), xv(s.y() / s.z(), 1.0);
    Au += xu * xu.transpose();
    bu += xu * u;
    Av += xv * xv.transpose();
    bv += xv * v;
    ++n;
  }
  if (n < 100) return false;
  const Eigen::Vector2d su = Au.ldlt().solve(bu), sv = Av.ldlt().solve(bv);
  CameraIntrinsics k;
  k.fx = su[0];
  k.cx = su[1];
  k.fy = sv[0];
  k.cy = sv[1];
  k.width = cloud.width;
  k.height = cloud.height;
  if (!(k.fx > 0 && k.fy > 0) || !std::isfinite(k.fx + k.fy + k.cx + k.cy)) return false;
  double sq = 0.0;
  int m = 0;
  for (std::size_t i = 0; i < cloud.size(); i += step) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!p.allFinite()) continue;
    const Eigen::Vector3d s = R_T * (p.cast<double>() - cloud.sensor_origin);
    double u, v;
    if (!k.project(s, &u, &v)) continue;
    const double du = u - static_cast<double>(i % cloud.width), dv = v - static_cast<double>(i / cloud.width);
    sq += du * du + dv * dv;
    ++m;
  }
  if (m == 0 || std::sqrt(sq / m) > max_rms_px) return false;
  *intrinsics = k;
  return true;
}

bool resectOrganizedView(const PointCloud& cloud, ResectedView* view, double max_rms_px) {
  if (!cloud.organized() || cloud.width <= 0) return false;
  const int step = std::max<int>(1, static_cast<int>(cloud.size() / 20000));
  std::vector<Eigen::Vector3d> X;
  std::vector<Eigen::Vector2d> x;
  for (std::size_t i = 0; i < cloud.size(); i += step) {
    if (!cloud.points[i].allFinite()) continue;
    X.push_back(cloud.points[i].cast<double>());
    x.emplace_back(static_cast<double>(i % cloud.width), static_cast<double>(i / cloud.width));
  }
  if (X.size() < 100) return false;
  // Normalisation: points and pixels centred, scaled to a mean distance of sqrt(3) and sqrt(2).
  Eigen::Vector3d X0 = Eigen::Vector3d::Zero();
  Eigen::Vector2d x0 = Eigen::Vector2d::Zero();
  for (std::size_t k = 0; k < X.size(); ++k) {
    X0 += X[k];
    x0 += x[k];
  }
  X0 /= static_cast<double>(X.size());
  x0 /= static_cast<double>(x.size());
  double sX = 0.0, sx = 0.0;
  for (std::size_t k = 0; k < X.size(); ++k) {
    sX += (X[k] - X0).norm();
    sx += (x[k] - x0).norm();
  }
  sX = std::sqrt(3.0) * static_cast<double>(X.size()) / std::max(sX, 1e-12);
  sx = std::sqrt(2.0) * static_cast<double>(x.size()) / std::max(sx, 1e-12);
  // A^T A of the DLT's two rows per correspondence; its eigenvector of the least eigenvalue is P.
  Eigen::Matrix<double, 12, 12> AtA = Eigen::Matrix<double, 12, 12>::Zero();
  for (std::size_t k = 0; k < X.size(); ++k) {
    const Eigen::Vector4d Xh((X[k] - X0).x() * sX, (X[k] - X0).y() * sX, (X[k] - X0).z() * sX, 1.0);
    const Eigen::Vector2d xn = (x[k] - x0) * sx;
    Eigen::Matrix<double, 12, 1> r1 = Eigen::Matrix<double, 12, 1>::Zero(), r2 = r1;
    r1.segment<4>(0) = Xh;
    r1.segment<4>(8) = -xn.x() * Xh;
    r2.segment<4>(4) = Xh;
    r2.segment<4>(8) = -xn.y() * Xh;
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(r1);
    AtA.selfadjointView<Eigen::Lower>().rankUpdate(r2);
  }
  AtA = AtA.selfadjointView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 12, 12>> eig(AtA);
  if (eig.info() != Eigen::Success) return false;
  const Eigen::Matrix<double, 12, 1> p = eig.eigenvectors().col(0);
  Eigen::Matrix<double, 3, 4> Pn;
  Pn << p.segment<4>(0).transpose(), p.segment<4>(4).transpose(), p.segment<4>(8).transpose();
  // Undo the normalisation: P = T_x^-1 Pn T_X.
  Eigen::Matrix3d Tx_inv = Eigen::Matrix3d::Identity();
  Tx_inv.topLeftCorner<2, 2>() /= sx;
  Tx_inv.topRightCorner<2, 1>() = x0;
  Eigen::Matrix4d TX = Eigen::Matrix4d::Identity();
  TX.topLeftCorner<3, 3>() *= sX;
  TX.topRightCorner<3, 1>() = -sX * X0;
  Eigen::Matrix<double, 3, 4> P = Tx_inv * Pn * TX;
  // The sign that puts the points in front of the camera (positive homogeneous depth).
  double depth_sum = 0.0;
  for (const Eigen::Vector3d& q : X) depth_sum += P.row(2).head<3>().dot(q) + P(2, 3);
  if (depth_sum < 0.0) P = -P;
  const Eigen::Matrix3d M = P.leftCols<3>();
  if (!(M.determinant() > 0.0)) return false;  // a mirrored grid: not the optical frame
  // RQ decomposition M = K R via the QR decomposition of the row- and column-reversed transpose.
  Eigen::Matrix3d J = Eigen::Matrix3d::Zero();
  J(0, 2) = J(1, 1) = J(2, 0) = 1.0;
  const Eigen::HouseholderQR<Eigen::Matrix3d> qr((J * M).transpose());
  const Eigen::Matrix3d Q = qr.householderQ();
  const Eigen::Matrix3d Rt = qr.matrixQR().triangularView<Eigen::Upper>();
  Eigen::Matrix3d K = J * Rt.transpose() * J;
  Eigen::Matrix3d R = J * Q.transpose();
  const Eigen::Vector3d signs(K(0, 0) < 0 ? -1.0 : 1.0, K(1, 1) < 0 ? -1.0 : 1.0, K(2, 2) < 0 ? -1.0 : 1.0);
  K = K * signs.asDiagonal();
  R = signs.asDiagonal() * R;
  if (!(std::abs(R.determinant() - 1.0) < 1e-6) || !(K(2, 2) > 0.0)) return false;
  K /= K(2, 2);
  if (!(K(0, 0) > 0.0 && K(1, 1) > 0.0) || std::abs(K(0, 1)) > 1e-3 * K(0, 0)) return false;
  const Eigen::Vector3d C = -M.colPivHouseholderQr().solve(P.col(3));
  ResectedView out;
  out.origin_W = C;
  out.R_WS = Eigen::Quaterniond(R.transpose()).normalized();
  if (out.R_WS.w() < 0.0) out.R_WS.coeffs() *= -1.0;  // one of the two signs: w >= 0, as grasp poses
  out.camera.fx = K(0, 0);
  out.camera.fy = K(1, 1);
  out.camera.cx = K(0, 2);
  out.camera.cy = K(1, 2);
  out.camera.width = cloud.width;
  out.camera.height = cloud.height;
  if (!C.allFinite() || !std::isfinite(out.camera.fx + out.camera.fy + out.camera.cx + out.camera.cy)) return false;
  double sq = 0.0;
  for (std::size_t k = 0; k < X.size(); ++k) {
    double u, v;
    if (!out.camera.project(R * (X[k] - C), &u, &v)) return false;
    sq += (u - x[k].x()) * (u - x[k].x()) + (v - x[k].y()) * (v - x[k].y());
  }
  out.rms_px = std::sqrt(sq / static_cast<double>(X.size()));
  if (!(out.rms_px <= max_rms_px)) return false;
  *view = out;
  return true;
}

}  // namespace raygrasp

#include "msvio/io/euroc_writer.h"

#include <algorithm>
#include <filesystem>
#include <fstream>

#include <fmt/format.h>
#include <opencv2/imgcodecs.hpp>

#include "msvio/io/sensor_yaml.h"

namespace msvio {
namespace fs = std::filesystem;

struct EurocWriter::File {
  std::string path;
  std::ofstream out;
};

namespace {

std::string num(double x) { return fmt::format("{}", x); }

std::string poseYaml(const Pose& T) {
  const Eigen::Matrix4d M = T.matrix();
  std::string s = "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) s += num(M(r, c)) + ((r != 3 || c != 3) ? ", " : "");
    if (r != 3) s += "\n         ";
  }
  return s + "]\n";
}

Status makeDir(const std::string& p) {
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) return Status::Errorf("cannot create folder '{}': {}", p, ec.message());
  return Status::Ok();
}

Status writeText(const std::string& path, const std::string& text) {
  std::ofstream f(path, std::ios::binary);
  f << text;
  f.close();
  if (!f) return Status::Errorf("cannot write '{}'", path);
  return Status::Ok();
}

}  // namespace

EurocWriter::EurocWriter(EurocWriter&&) noexcept = default;
EurocWriter& EurocWriter::operator=(EurocWriter&&) noexcept = default;
EurocWriter::~EurocWriter() = default;

Result<EurocWriter> EurocWriter::create(const std::string& root, int png_compression) {
  EurocWriter w;
  w.mav0_ = (fs::path(root) / "mav0").string();
  w.png_compression_ = std::clamp(png_compression, 0, 9);
  if (Status s = makeDir(w.mav0_); !s.ok()) return s;
  return w;
}

Status EurocWriter::openCsv(const std::string& path, const std::string& header, std::unique_ptr<File>* f) {
  *f = std::make_unique<File>();
  (*f)->path = path;
  (*f)->out.open(path, std::ios::binary | std::ios::trunc);
  if (!(*f)->out) return Status::Errorf("cannot open '{}' for writing", path);
  (*f)->out << header << '\n';
  return Status::Ok();
}

Status EurocWriter::writePng(const std::string& path, const cv::Mat& img) {
  const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, png_compression_, cv::IMWRITE_PNG_STRATEGY,
                                   cv::IMWRITE_PNG_STRATEGY_DEFAULT};
  bool ok = false;
  try {
    ok = cv::imwrite(path, img, params);
  } catch (const cv::Exception& e) {
    return Status::Errorf("cannot write '{}': {}", path, e.what());
  }
  if (!ok) return Status::Errorf("cannot write '{}'", path);
  return Status::Ok();
}

Result<int> EurocWriter::addCamera(const CameraCalibration& calib) {
  const std::string dir = (fs::path(mav0_) / calib.name).string();
  if (Status s = makeDir(dir + "/data"); !s.ok()) return s;
  if (Status s = writeCameraSensorYaml(dir + "/sensor.yaml", calib); !s.ok()) return s;
  std::unique_ptr<File> f;
  if (Status s = openCsv(dir + "/data.csv", "#timestamp [ns],filename", &f); !s.ok()) return s;
  cam_dirs_.push_back(dir);
  cam_csv_.push_back(std::move(f));
  return static_cast<int>(cam_dirs_.size()) - 1;
}

Status EurocWriter::writeImage(int cam, Timestamp t_ns, const cv::Mat& image) {
  if (cam < 0 || cam >= static_cast<int>(cam_dirs_.size())) return Status::Errorf("no camera {}", cam);
  const std::string name = fmt::format("{}.png", t_ns);
  if (Status s = writePng(cam_dirs_[cam] + "/data/" + name, image); !s.ok()) return s;
  cam_csv_[cam]->out << t_ns << ',' << name << '\n';
  return Status::Ok();
}

Result<int> EurocWriter::addDepth(const DepthCalibration& calib) {
  const std::string dir = (fs::path(mav0_) / calib.name).string();
  if (Status s = makeDir(dir + "/data"); !s.ok()) return s;
  const std::string yaml = fmt::format(
      "%YAML:1.0\n# Depth camera (written by msvio sim), registered to camera {}.\nsensor_type: depth\n"
      "depth_scale: {}   # [m per unit of the 16-bit PNG]\nmin_range: {}     # [m]\nmax_range: {}     # [m]\n"
      "camera_index: {}\n",
      calib.camera_index, num(calib.scale_m), num(calib.min_range_m), num(calib.max_range_m), calib.camera_index);
  if (Status s = writeText(dir + "/sensor.yaml", yaml); !s.ok()) return s;
  std::unique_ptr<File> f;
  if (Status s = openCsv(dir + "/data.csv", "#timestamp [ns],filename", &f); !s.ok()) return s;
  depth_dirs_.push_back(dir);
  depth_csv_.push_back(std::move(f));
  return static_cast<int>(depth_dirs_.size()) - 1;
}

Status EurocWriter::writeDepth(int depth, Timestamp t_ns, const cv::Mat& depth16) {
  if (depth < 0 || depth >= static_cast<int>(depth_dirs_.size())) return Status::Errorf("no depth camera {}", depth);
  if (depth16.type() != CV_16UC1) return Status::Error("depth images must be CV_16UC1");
  const std::string name = fmt::format("{}.png", t_ns);
  if (Status s = writePng(depth_dirs_[depth] + "/data/" + name, depth16); !s.ok()) return s;
  depth_csv_[depth]->out << t_ns << ',' << name << '\n';
  return Status::Ok();
}

Status EurocWriter::setImu(const ImuCalibration& calib) {
  const std::string dir = (fs::path(mav0_) / calib.name).string();
  if (Status s = makeDir(dir); !s.ok()) return s;
  if (Status s = writeImuSensorYaml(dir + "/sensor.yaml", calib); !s.ok()) return s;
  return openCsv(dir + "/data.csv",
                 "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
                 "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]",
                 &imu_csv_);
}

Status EurocWriter::writeImu(const ImuSample& s) {
  if (!imu_csv_) return Status::Error("writeImu before setImu");
  imu_csv_->out << fmt::format("{},{},{},{},{},{},{}\n", s.t_ns, s.gyro.x(), s.gyro.y(), s.gyro.z(), s.acc.x(),
                               s.acc.y(), s.acc.z());
  return Status::Ok();
}

Status EurocWriter::setRange(const RangeCalibration& calib) {
  const std::string dir = (fs::path(mav0_) / calib.name).string();
  if (Status s = makeDir(dir); !s.ok()) return s;
  const std::string yaml = "%YAML:1.0\n# Downward rangefinder (written by msvio sim); measures along +z.\n"
                           "sensor_type: range\n" +
                           poseYaml(calib.T_br) +
                           fmt::format("max_range: {}   # [m]\nnoise_std: {}   # [m]\n", num(calib.max_range_m),
                                       num(calib.noise_std_m));
  if (Status s = writeText(dir + "/sensor.yaml", yaml); !s.ok()) return s;
  return openCsv(dir + "/data.csv", "#timestamp [ns],range [m]", &range_csv_);
}

Status EurocWriter::writeRange(const RangeSample& s) {
  if (!range_csv_) return Status::Error("writeRange before setRange");
  range_csv_->out << fmt::format("{},{}\n", s.t_ns, s.range_m);
  return Status::Ok();
}

Status EurocWriter::writeGroundTruth(const GroundTruthState& s) {
  if (!gt_csv_) {
    const std::string dir = (fs::path(mav0_) / "state_groundtruth_estimate0").string();
    if (Status st = makeDir(dir); !st.ok()) return st;
    if (Status st = openCsv(dir + "/data.csv",
                            "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], "
                            "q_RS_z [], v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], "
                            "b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], b_w_RS_S_z [rad s^-1], "
                            "b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]",
                            &gt_csv_);
        !st.ok()) {
      return st;
    }
  }
  const Pose& T = s.T_wb;
  gt_csv_->out << fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", s.t_ns, T.p.x(), T.p.y(),
                              T.p.z(), T.q.w(), T.q.x(), T.q.y(), T.q.z(), s.v_w.x(), s.v_w.y(), s.v_w.z(),
                              s.gyro_bias.x(), s.gyro_bias.y(), s.gyro_bias.z(), s.acc_bias.x(), s.acc_bias.y(),
                              s.acc_bias.z());
  return Status::Ok();
}

Status EurocWriter::close() {
  Status first;
  auto finish = [&first](std::unique_ptr<File>& f) {
    if (!f) return;
    f->out.close();
    if (!f->out && first.ok()) first = Status::Errorf("error writing '{}'", f->path);
  };
  for (auto& f : cam_csv_) finish(f);
  for (auto& f : depth_csv_) finish(f);
  finish(imu_csv_);
  finish(range_csv_);
  finish(gt_csv_);
  return first;
}

}  // namespace msvio

#include <gtest/gtest.h>
#include <spdlog/sinks/ringbuffer_sink.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <tuple>

#include "io_test_util.h"
#include "msvio/core/logging.h"
#include "msvio/io/euroc_reader.h"
#include "msvio/io/sensor_yaml.h"

namespace msvio {
namespace {

namespace fs = std::filesystem;
using testing_io::contains;
using testing_io::eurocStatic;
using testing_io::TempDir;
using testing_io::writeFile;

constexpr Timestamp kT0 = 1'000'000'000'000;  // 1000 s
constexpr Timestamp kImuDt = 5'000'000;       // 200 Hz
constexpr Timestamp kCamDt = 50'000'000;      // 20 Hz

/// Sorting key of the merged stream: time, then source priority (IMU, range, camera, depth), then id.
std::tuple<Timestamp, int, int> key(const Measurement& m) {
  if (const auto* s = std::get_if<ImuSample>(&m)) return {s->t_ns, 0, 0};
  if (const auto* s = std::get_if<RangeSample>(&m)) return {s->t_ns, 1, 0};
  if (const auto* s = std::get_if<CameraFrameRef>(&m)) return {s->t_ns, 2, s->cam_id};
  const auto& d = std::get<DepthFrameRef>(m);
  return {d.t_ns, 3, d.depth_id};
}

std::vector<const DatasetWarning*> warningsOf(const DatasetReader& r, WarningKind k) {
  std::vector<const DatasetWarning*> out;
  for (const auto& w : r.warnings()) {
    if (w.kind == k) out.push_back(&w);
  }
  return out;
}

/// A small valid mav0: cam0 with `frames` 16x12 PNGs, imu0 with 10 samples per frame.
struct Fixture {
  TempDir dir;
  fs::path mav0;
  int frames;
  explicit Fixture(int n_frames = 5) : mav0(dir.path() / "mav0"), frames(n_frames) {
    fs::create_directories(mav0 / "cam0" / "data");
    fs::create_directories(mav0 / "imu0");
    CameraCalibration cam;
    cam.width = 16;
    cam.height = 12;
    EXPECT_TRUE(writeCameraSensorYaml((mav0 / "cam0" / "sensor.yaml").string(), cam).ok());
    EXPECT_TRUE(writeImuSensorYaml((mav0 / "imu0" / "sensor.yaml").string(), ImuCalibration{}).ok());
    std::string csv = "#timestamp [ns],filename\n";
    for (int i = 0; i < frames; ++i) {
      const Timestamp t = kT0 + i * kCamDt;
      cv::Mat img(12, 16, CV_8UC1, cv::Scalar(10 * i));
      cv::imwrite((mav0 / "cam0" / "data" / (std::to_string(t) + ".png")).string(), img);
      csv += std::to_string(t) + "," + std::to_string(t) + ".png\n";
    }
    writeFile(mav0 / "cam0" / "data.csv", csv);
    setImuRows(imuRows(frames * 10));
  }
  static std::vector<std::string> imuRows(int n) {
    std::vector<std::string> rows;
    for (int i = 0; i < n; ++i) {
      rows.push_back(fmt::format("{},0.01,0.02,{},0.1,0.2,9.81", kT0 + i * kImuDt, 0.001 * i));
    }
    return rows;
  }
  void setImuRows(const std::vector<std::string>& rows) {
    std::string csv =
        "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y,w_RS_S_z,a_RS_S_x [m s^-2],a_RS_S_y,a_RS_S_z\n";
    for (const auto& r : rows) csv += r + "\n";
    writeFile(mav0 / "imu0" / "data.csv", csv);
  }
  std::string imuCsv() const { return (mav0 / "imu0" / "data.csv").string(); }
  std::string camCsv() const { return (mav0 / "cam0" / "data.csv").string(); }
};

TEST(EurocReader, RealDataCountsAndOrder) {
  auto r = openEuroc(eurocStatic());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->format(), "euroc");
  ASSERT_EQ(r->cameras().size(), 2u);
  EXPECT_EQ(r->cameras()[0].name, "cam0");
  EXPECT_EQ(r->cameras()[1].name, "cam1");
  EXPECT_EQ(r->cameras()[0].fx, 458.654);
  EXPECT_EQ(r->cameras()[0].T_bc.p.x(), -0.0216401454975);
  EXPECT_EQ(r->cameras()[1].T_bc.p.x(), -0.0198435579556);
  ASSERT_TRUE(r->imu().has_value());
  EXPECT_EQ(r->imu()->gyro_noise_density, 1.6968e-04);
  EXPECT_EQ(r->imageTimes(0).size(), 95u);
  EXPECT_EQ(r->imageTimes(1).size(), 95u);
  EXPECT_EQ(r->imuSamples().size(), 971u);
  EXPECT_EQ(r->size(), 95u + 95u + 971u);
  ASSERT_EQ(r->groundTruth().size(), 1u);
  EXPECT_EQ(r->groundTruth()[0].name, "state_groundtruth_estimate0");
  EXPECT_TRUE(fs::exists(r->groundTruth()[0].path));

  // cam1/data.csv has 99 rows, the last 4 without an image: exactly those are skipped.
  const auto missing = warningsOf(*r, WarningKind::kMissingImage);
  ASSERT_EQ(missing.size(), 4u);
  for (size_t i = 0; i < missing.size(); ++i) {
    EXPECT_TRUE(contains(missing[i]->file, "cam1/data.csv"));
    EXPECT_EQ(missing[i]->line, 97 + static_cast<int>(i));
    EXPECT_TRUE(contains(missing[i]->message, "cam1/data.csv:" + std::to_string(97 + i) + ": image file"));
    EXPECT_TRUE(contains(missing[i]->message, ".png does not exist")) << missing[i]->message;
  }
  EXPECT_EQ(r->warnings().size(), 4u) << r->warningSummary();
  EXPECT_TRUE(contains(r->warningSummary(), "missing-image: 4")) << r->warningSummary();
  for (const auto& s : r->streams()) {
    if (s.name == "cam1") {
      EXPECT_EQ(s.rows_read, 99u);
      EXPECT_EQ(s.count, 95u);
    }
  }

  Measurement m;
  size_t n = 0, n_imu = 0, n_cam[2] = {0, 0};
  std::tuple<Timestamp, int, int> last{-1, 0, 0};
  while (r->next(m)) {
    const auto k = key(m);
    EXPECT_LT(last, k) << "stream not strictly ordered at element " << n;
    last = k;
    ++n;
    if (std::holds_alternative<ImuSample>(m)) ++n_imu;
    if (const auto* c = std::get_if<CameraFrameRef>(&m)) ++n_cam[c->cam_id];
  }
  EXPECT_EQ(n, r->size());
  EXPECT_EQ(n_imu, 971u);
  EXPECT_EQ(n_cam[0], 95u);
  EXPECT_EQ(n_cam[1], 95u);

  r->rewind();
  ASSERT_TRUE(r->next(m));
  ASSERT_TRUE(std::holds_alternative<ImuSample>(m));
  EXPECT_EQ(std::get<ImuSample>(m).t_ns, 1403715273262142976);
  EXPECT_EQ(std::get<ImuSample>(m).acc.x(), 9.0874956666666655);
  ASSERT_TRUE(r->next(m));
  ASSERT_TRUE(std::holds_alternative<CameraFrameRef>(m));
  auto img = r->loadImage(std::get<CameraFrameRef>(m));
  ASSERT_TRUE(img.ok()) << img.status().message();
  EXPECT_EQ(img->image.cols, 752);
  EXPECT_EQ(img->image.rows, 480);
  EXPECT_EQ(img->image.type(), CV_8UC1);
  EXPECT_EQ(img->t_ns, 1403715273262142976);
  EXPECT_EQ(img->cam_id, 0);
}

TEST(EurocReader, AcceptsMav0ItselfAndSelectsCameras) {
  DatasetOptions opts;
  opts.cameras = {"cam1"};
  auto r = openEuroc(eurocStatic() + "/mav0", opts);
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->cameras().size(), 1u);
  EXPECT_EQ(r->cameras()[0].name, "cam1");
  EXPECT_EQ(r->imageTimes(0).size(), 95u);
  opts.cameras = {"cam7"};
  auto bad = openEuroc(eurocStatic(), opts);
  ASSERT_FALSE(bad.ok());
  EXPECT_TRUE(contains(bad.status().message(), "'cam7'")) << bad.status().message();
}

TEST(EurocReader, NextLoadedDecodesEveryFrame) {
  Fixture f(4);
  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  LoadedMeasurement m;
  int images = 0, imu = 0;
  while (r->nextLoaded(m)) {
    if (const auto* img = std::get_if<ImageFrame>(&m)) {
      EXPECT_EQ(img->t_ns, kT0 + images * kCamDt);
      EXPECT_EQ(img->image.at<uint8_t>(3, 4), 10 * images);
      ++images;
    }
    if (std::holds_alternative<ImuSample>(m)) ++imu;
  }
  EXPECT_EQ(images, 4);
  EXPECT_EQ(imu, 40);
  EXPECT_TRUE(r->warnings().empty()) << r->warningSummary();
}

TEST(EurocReader, MissingFoldersAndFilesAreErrors) {
  TempDir dir;
  auto a = openEuroc(dir.str("nope"));
  ASSERT_FALSE(a.ok());
  EXPECT_TRUE(contains(a.status().message(), "nope: no such folder")) << a.status().message();
  auto b = openEuroc(dir.str());
  ASSERT_FALSE(b.ok());
  EXPECT_TRUE(contains(b.status().message(), "not an EuRoC/ASL folder")) << b.status().message();

  {
    Fixture f;
    fs::remove(f.mav0 / "imu0" / "data.csv");
    auto r = openEuroc(f.dir.str());
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.status().message(), "imu0/data.csv: missing IMU data file"))
        << r.status().message();
  }
  {
    Fixture f;
    fs::remove(f.mav0 / "cam0" / "sensor.yaml");
    auto r = openEuroc(f.dir.str());
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.status().message(), "cam0/sensor.yaml: missing camera calibration"))
        << r.status().message();
  }
  {
    Fixture f;
    fs::remove_all(f.mav0 / "cam0" / "data");
    auto r = openEuroc(f.dir.str());
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.status().message(), "cam0/data: missing image folder")) << r.status().message();
  }
  {
    Fixture f;
    fs::remove_all(f.mav0 / "imu0");
    auto r = openEuroc(f.dir.str());
    ASSERT_FALSE(r.ok());
    EXPECT_TRUE(contains(r.status().message(), "no imu0/ folder")) << r.status().message();
    DatasetOptions opts;
    opts.require_imu = false;
    auto ok = openEuroc(f.dir.str(), opts);
    ASSERT_TRUE(ok.ok()) << ok.status().message();
    EXPECT_EQ(ok->size(), 5u);
  }
  {
    Fixture f;
    fs::permissions(f.mav0 / "imu0" / "data.csv", fs::perms::none);
    if (::access(f.imuCsv().c_str(), R_OK) != 0) {  // root can read anyway: then skip this check
      auto r = openEuroc(f.dir.str());
      ASSERT_FALSE(r.ok());
      EXPECT_TRUE(contains(r.status().message(), "imu0/data.csv: cannot open file")) << r.status().message();
    }
  }
}

TEST(EurocReader, MalformedRowsAreSkippedWithFileAndLine) {
  Fixture f;
  auto rows = Fixture::imuRows(50);
  rows[3] = fmt::format("{},0.01,0.02,0.03,0.1,0.2", kT0 + 3 * kImuDt);        // 6 columns: file line 5
  rows[7] = fmt::format("{},0.01,abc,0.03,0.1,0.2,9.8", kT0 + 7 * kImuDt);     // non-number: line 9
  rows[8] = fmt::format("12x4,0.01,0.02,0.03,0.1,0.2,9.8");                    // bad stamp: line 10
  rows[9] = fmt::format("{},0.01,0.02,0.03,0.1,0.2,9.8,1", kT0 + 9 * kImuDt);  // 8 columns: line 11
  rows[10] = "";                                                               // blank: ignored
  f.setImuRows(rows);
  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->imuSamples().size(), 45u);
  const auto bad = warningsOf(*r, WarningKind::kMalformedRow);
  ASSERT_EQ(bad.size(), 4u) << r->warningSummary();
  const int lines[] = {5, 9, 10, 11};
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(bad[i]->line, lines[i]);
    EXPECT_TRUE(contains(bad[i]->message, f.imuCsv() + ":" + std::to_string(lines[i]) + ": "))
        << bad[i]->message;
  }
  EXPECT_TRUE(contains(bad[0]->message, "expected 7 columns, got 6")) << bad[0]->message;
  EXPECT_TRUE(contains(bad[1]->message, "'abc' is not a number")) << bad[1]->message;
  EXPECT_TRUE(contains(bad[2]->message, "time stamp '12x4'")) << bad[2]->message;
  // Samples 7-10 are gone: 6 -> 11 is a 5-period gap (> 3, the default threshold); 2 -> 4 is not.
  const auto gaps = warningsOf(*r, WarningKind::kImuGap);
  ASSERT_EQ(gaps.size(), 1u);
  EXPECT_EQ(gaps[0]->t_ns, kT0 + 6 * kImuDt);
  EXPECT_TRUE(contains(gaps[0]->message, "(5.0 sample periods)")) << gaps[0]->message;
}

TEST(EurocReader, NonFiniteValuesAreSkipped) {
  Fixture f;
  auto rows = Fixture::imuRows(50);
  rows[5] = fmt::format("{},nan,0.02,0.03,0.1,0.2,9.8", kT0 + 5 * kImuDt);
  rows[6] = fmt::format("{},0.01,0.02,0.03,inf,0.2,9.8", kT0 + 6 * kImuDt);
  rows[20] = fmt::format("{},0.01,0.02,0.03,0.1,-INF,9.8", kT0 + 20 * kImuDt);
  f.setImuRows(rows);
  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->imuSamples().size(), 47u);
  const auto bad = warningsOf(*r, WarningKind::kNonFinite);
  ASSERT_EQ(bad.size(), 3u);
  EXPECT_EQ(bad[0]->line, 7);
  EXPECT_EQ(bad[1]->line, 8);
  EXPECT_EQ(bad[2]->line, 22);
  EXPECT_TRUE(contains(bad[0]->message, "column 2 'nan' is not finite")) << bad[0]->message;
  for (const auto& s : r->imuSamples()) EXPECT_TRUE(s.gyro.allFinite() && s.acc.allFinite());
}

TEST(EurocReader, OutOfOrderAndDuplicateStampsAreDropped) {
  Fixture f;
  auto rows = Fixture::imuRows(50);
  rows[10] = rows[9];                                            // duplicate (line 12)
  rows[20] = fmt::format("{},0,0,0,0,0,9.8", kT0 + 2 * kImuDt);  // back in time (line 22)
  f.setImuRows(rows);
  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->imuSamples().size(), 48u);
  const auto dup = warningsOf(*r, WarningKind::kDuplicate);
  const auto ooo = warningsOf(*r, WarningKind::kOutOfOrder);
  ASSERT_EQ(dup.size(), 1u);
  ASSERT_EQ(ooo.size(), 1u);
  EXPECT_EQ(dup[0]->line, 12);
  EXPECT_TRUE(contains(dup[0]->message, "duplicate time stamp")) << dup[0]->message;
  EXPECT_TRUE(contains(dup[0]->message, "line 11")) << dup[0]->message;
  EXPECT_EQ(ooo[0]->line, 22);
  EXPECT_EQ(ooo[0]->t_ns, kT0 + 2 * kImuDt);
  for (size_t i = 1; i < r->imuSamples().size(); ++i) {
    EXPECT_LT(r->imuSamples()[i - 1].t_ns, r->imuSamples()[i].t_ns);
  }
}

TEST(EurocReader, ImuGapIsReportedWithTimeAndLength) {
  Fixture f;
  auto rows = Fixture::imuRows(50);
  rows.erase(rows.begin() + 20, rows.begin() + 24);  // samples 19 -> 24: 25 ms = 5 periods
  f.setImuRows(rows);
  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  const auto gaps = warningsOf(*r, WarningKind::kImuGap);
  ASSERT_EQ(gaps.size(), 1u) << r->warningSummary();
  EXPECT_EQ(gaps[0]->t_ns, kT0 + 19 * kImuDt);
  EXPECT_TRUE(contains(gaps[0]->message, "gap of 25.000 ms (5.0 sample periods)")) << gaps[0]->message;
  EXPECT_TRUE(contains(gaps[0]->message, "0.095 s from the start")) << gaps[0]->message;
  EXPECT_EQ(r->imuSamples().size(), 46u);  // kept: the estimator decides

  DatasetOptions opts;
  opts.imu_gap_factor = 6.0;
  auto r2 = openEuroc(f.dir.str(), opts);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->warningCount(WarningKind::kImuGap), 0u);
}

TEST(EurocReader, MissingImageRowIsSkippedAndNamed) {
  Fixture f;
  const Timestamp t2 = kT0 + 2 * kCamDt;
  fs::remove(f.mav0 / "cam0" / "data" / (std::to_string(t2) + ".png"));
  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->imageTimes(0).size(), 4u);
  const auto w = warningsOf(*r, WarningKind::kMissingImage);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0]->line, 4);
  EXPECT_EQ(w[0]->t_ns, t2);
  EXPECT_TRUE(contains(w[0]->message, std::to_string(t2) + ".png does not exist: row skipped"))
      << w[0]->message;
}

TEST(EurocReader, CorruptImagesAreSkippedAtLoadTime) {
  Fixture f;
  const fs::path data = f.mav0 / "cam0" / "data";
  const std::string png1 = (data / (std::to_string(kT0 + kCamDt) + ".png")).string();
  const std::string png3 = (data / (std::to_string(kT0 + 3 * kCamDt) + ".png")).string();
  const std::string png4 = (data / (std::to_string(kT0 + 4 * kCamDt) + ".png")).string();
  // Truncate a PNG to half its bytes, empty another, and give a third the wrong size.
  const std::string full = testing_io::readFile(png1);
  writeFile(png1, full.substr(0, full.size() / 2));
  writeFile(png3, "");
  cv::imwrite(png4, cv::Mat(10, 16, CV_8UC1, cv::Scalar(0)));
  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->imageTimes(0).size(), 5u);  // all files exist at open
  EXPECT_TRUE(r->warnings().empty());
  LoadedMeasurement m;
  std::vector<Timestamp> loaded;
  while (r->nextLoaded(m)) {
    if (const auto* img = std::get_if<ImageFrame>(&m)) loaded.push_back(img->t_ns);
  }
  EXPECT_EQ(loaded, (std::vector<Timestamp>{kT0, kT0 + 2 * kCamDt}));
  const auto bad = warningsOf(*r, WarningKind::kBadImage);
  ASSERT_EQ(bad.size(), 3u) << r->warningSummary();
  EXPECT_EQ(bad[0]->line, 3);
  EXPECT_TRUE(contains(bad[0]->message, png1 + " cannot be decoded: truncated or damaged: chunk 'IDAT'"))
      << bad[0]->message;
  EXPECT_EQ(bad[1]->line, 5);
  EXPECT_TRUE(contains(bad[1]->message, png3 + " cannot be decoded: the file is empty")) << bad[1]->message;
  EXPECT_TRUE(contains(bad[2]->message, "is 16x10 but cam0 says 16x12")) << bad[2]->message;
  // Direct loadImage returns the error as well.
  auto direct = r->loadImage(CameraFrameRef{kT0 + kCamDt, 0, 1});
  ASSERT_FALSE(direct.ok());
  EXPECT_TRUE(contains(direct.status().message(), f.camCsv() + ":3: image")) << direct.status().message();
}

TEST(EurocReader, MalformedCameraCsvRows) {
  Fixture f;
  std::string csv = testing_io::readFile(f.camCsv());
  csv += "1000300000000\n";          // line 7: one column
  csv += "abc,1000300000000.png\n";  // line 8: bad stamp
  csv += "-5,x.png\n";               // line 9: negative stamp
  writeFile(f.camCsv(), csv);
  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->imageTimes(0).size(), 5u);
  const auto bad = warningsOf(*r, WarningKind::kMalformedRow);
  ASSERT_EQ(bad.size(), 3u);
  EXPECT_EQ(bad[0]->line, 7);
  EXPECT_EQ(bad[1]->line, 8);
  EXPECT_EQ(bad[2]->line, 9);
}

TEST(EurocReader, MalformedSensorYamlIsAnError) {
  Fixture f;
  writeFile(f.mav0 / "imu0" / "sensor.yaml",
            "sensor_type: imu\nrate_hz: 200\ngyroscope_noise_density: [1]\ngyroscope_random_walk: 1\n"
            "accelerometer_noise_density: 1\naccelerometer_random_walk: 1\n");
  auto r = openEuroc(f.dir.str());
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(
      contains(r.status().message(), "imu0/sensor.yaml:3: key 'gyroscope_noise_density': expected a number"))
      << r.status().message();
}

TEST(EurocReader, DepthAndRangeStreams) {
  Fixture f(3);
  fs::create_directories(f.mav0 / "depth0" / "data");
  fs::create_directories(f.mav0 / "depth1" / "data");
  std::string csv0 = "#timestamp [ns],filename\n", csv1 = csv0;
  for (int i = 0; i < 3; ++i) {
    const Timestamp t = kT0 + i * kCamDt + 1000;
    cv::Mat mm(12, 16, CV_16UC1, cv::Scalar(1500 + i));  // millimetres
    mm.at<uint16_t>(0, 0) = 0;                           // no measurement
    cv::imwrite((f.mav0 / "depth0" / "data" / (std::to_string(t) + ".png")).string(), mm);
    csv0 += std::to_string(t) + "," + std::to_string(t) + ".png\n";
    cv::Mat m(12, 16, CV_32FC1, cv::Scalar(2.25f + static_cast<float>(i)));
    m.at<float>(1, 1) = std::nanf("");
    const std::string ext = i == 1 ? ".exr" : ".tiff";  // both 32-bit float formats
    cv::imwrite((f.mav0 / "depth1" / "data" / (std::to_string(t) + ext)).string(), m);
    csv1 += std::to_string(t) + "," + std::to_string(t) + ext + "\n";
  }
  writeFile(f.mav0 / "depth0" / "data.csv", csv0);
  writeFile(f.mav0 / "depth1" / "data.csv", csv1);
  writeFile(f.mav0 / "depth1" / "sensor.yaml", "sensor_type: depth\ncamera_index: 0\nmax_range: 6\n");
  writeFile(f.mav0 / "range0" / "data.csv",
            fmt::format("#timestamp [ns],range [m]\n{},1.5\n{},nan\n{},1.25\n", kT0 + 7, kT0 + 8, kT0 + 9));

  auto r = openEuroc(f.dir.str());
  ASSERT_TRUE(r.ok()) << r.status().message();
  ASSERT_EQ(r->depthCameras().size(), 2u);
  EXPECT_EQ(r->depthCameras()[0].scale_m, 0.001);
  EXPECT_EQ(r->depthCameras()[1].max_range_m, 6.0);
  EXPECT_EQ(r->depthCameras()[1].camera_index, 0);
  ASSERT_EQ(r->rangeSamples().size(), 2u);
  EXPECT_EQ(r->rangeSamples()[1].range_m, 1.25);
  EXPECT_EQ(r->warningCount(WarningKind::kNonFinite), 1u);

  LoadedMeasurement m;
  int depth_frames[2] = {0, 0}, ranges = 0;
  while (r->nextLoaded(m)) {
    if (const auto* d = std::get_if<DepthFrame>(&m)) {
      const int i = depth_frames[d->depth_id]++;
      ASSERT_EQ(d->depth.type(), CV_32FC1);
      EXPECT_EQ(d->cam_id, 0);
      if (d->depth_id == 0) {
        EXPECT_FLOAT_EQ(d->depth.at<float>(5, 5), static_cast<float>((1500 + i) * 0.001));
        EXPECT_EQ(d->depth.at<float>(0, 0), 0.0f);
      } else {
        EXPECT_FLOAT_EQ(d->depth.at<float>(5, 5), 2.25f + static_cast<float>(i));
        EXPECT_EQ(d->depth.at<float>(1, 1), 0.0f);  // NaN -> 0 (no measurement)
      }
    }
    if (std::holds_alternative<RangeSample>(m)) ++ranges;
  }
  EXPECT_EQ(depth_frames[0], 3);
  EXPECT_EQ(depth_frames[1], 3);
  EXPECT_EQ(ranges, 2);

  DatasetOptions opts;
  opts.use_depth = false;
  opts.use_range = false;
  auto r2 = openEuroc(f.dir.str(), opts);
  ASSERT_TRUE(r2.ok());
  EXPECT_TRUE(r2->depthCameras().empty());
  EXPECT_EQ(r2->size(), 3u + 30u);
}

TEST(EurocReader, WarningsGoToTheNamedLoggerWithALimit) {
  Fixture f;
  auto rows = Fixture::imuRows(50);
  for (int i = 10; i < 20; ++i) rows[static_cast<size_t>(i)] = "garbage";
  f.setImuRows(rows);
  auto sink = std::make_shared<spdlog::sinks::ringbuffer_sink_mt>(100);
  auto logger = getLogger("io_test_logger");
  logger->sinks().clear();
  logger->sinks().push_back(sink);
  DatasetOptions opts;
  opts.max_logged_warnings = 3;
  opts.imu_gap_factor = 100;
  auto r = openEuroc(f.dir.str(), opts, "io_test_logger");
  ASSERT_TRUE(r.ok()) << r.status().message();
  EXPECT_EQ(r->warningCount(WarningKind::kMalformedRow), 10u);  // all collected
  const auto logged = sink->last_formatted();
  ASSERT_EQ(logged.size(), 4u);  // 3 warnings + "further ... not logged"
  EXPECT_TRUE(contains(logged[0], f.imuCsv() + ":12: expected 7 columns, got 1")) << logged[0];
  EXPECT_TRUE(contains(logged[3], "further 'malformed-row' warnings are not logged")) << logged[3];
}

TEST(EurocReader, InvalidOptionsAreRejected) {
  DatasetOptions opts;
  opts.depth_scale = -1;
  auto r = openEuroc(eurocStatic(), opts);
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(contains(r.status().message(), "'depth_scale'")) << r.status().message();
}

}  // namespace
}  // namespace msvio

// libFuzzer target: the TUM-format readers — trajectories (readTumTrajectory), covariance files,
// ground truth (readGroundTruth: TUM or EuRoC CSV) and a TUM RGB-D folder's rgb.txt — and the
// seconds parser. Byte 0 picks the reader. Invariants: stamps strictly increase, poses are
// finite with unit quaternions, and a parsed stamp formats and parses back to itself.
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <variant>

#include "fuzz_util.h"
#include "msvio/io/trajectory_io.h"
#include "msvio/io/tum_rgbd_reader.h"

namespace {

namespace fs = std::filesystem;

void checkTrajectory(const msvio::Trajectory& traj) {
  for (size_t i = 0; i < traj.size(); ++i) {
    if (i > 0) MSVIO_FUZZ_CHECK(traj[i].t_ns > traj[i - 1].t_ns);
    MSVIO_FUZZ_CHECK(traj[i].pose.p.allFinite());
    MSVIO_FUZZ_CHECK(std::abs(traj[i].pose.q.norm() - 1.0) < 1e-9);
  }
}

/// Every whitespace-separated token that parses as seconds must survive format -> parse.
void checkSecondsRoundTrip(const std::string& text) {
  size_t i = 0;
  for (int tokens = 0; i < text.size() && tokens < 64; ++tokens) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    size_t j = i;
    while (j < text.size() && !std::isspace(static_cast<unsigned char>(text[j]))) ++j;
    if (j == i) break;
    msvio::Timestamp t = 0, back = 0;
    bool out_of_range = false;
    if (msvio::io::parseSecondsToNs(text.substr(i, j - i), &t, &out_of_range)) {
      MSVIO_FUZZ_CHECK(!out_of_range);
      MSVIO_FUZZ_CHECK(msvio::io::parseSecondsToNs(msvio::io::formatNsAsSeconds(t), &back));
      MSVIO_FUZZ_CHECK(back == t);
    }
    i = j;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const std::string text(reinterpret_cast<const char*>(data) + 1, size - 1);
  const fs::path& dir = msvio::fuzz::scratch();
  switch (data[0] % 4) {
    case 0: {
      msvio::fuzz::writeText(dir / "traj.tum", text);
      auto traj = msvio::io::readTumTrajectory((dir / "traj.tum").string());
      if (traj.ok()) checkTrajectory(*traj);
      break;
    }
    case 1: {
      msvio::fuzz::writeText(dir / "cov.txt", text);
      auto cov = msvio::io::readCovariance((dir / "cov.txt").string());
      if (cov.ok()) {
        for (size_t i = 1; i < cov->size(); ++i) MSVIO_FUZZ_CHECK((*cov)[i].t_ns > (*cov)[i - 1].t_ns);
      }
      break;
    }
    case 2: {
      msvio::fuzz::writeText(dir / "gt.csv", text);
      auto gt = msvio::io::readGroundTruth((dir / "gt.csv").string());
      if (gt.ok()) checkTrajectory(gt->poses);
      break;
    }
    default: {
      static const fs::path rgbd = [&] {
        const fs::path d = dir / "rgbd";
        fs::create_directories(d / "rgb");
        cv::imwrite((d / "rgb" / "1.png").string(), cv::Mat(480, 640, CV_8UC3, cv::Scalar(1, 2, 3)));
        return d;
      }();
      msvio::fuzz::writeText(rgbd / "rgb.txt", text);
      msvio::DatasetOptions opts;
      opts.max_logged_warnings = 0;
      auto reader = msvio::openTumRgbd(rgbd.string(), opts);
      if (reader.ok()) {
        msvio::Measurement m;
        msvio::Timestamp last = std::numeric_limits<msvio::Timestamp>::min();
        while (reader->next(m)) {
          const msvio::Timestamp t = std::visit([](const auto& x) { return x.t_ns; }, m);
          MSVIO_FUZZ_CHECK(t >= last);
          last = t;
        }
      }
      break;
    }
  }
  checkSecondsRoundTrip(text.substr(0, 4096));
  return 0;
}

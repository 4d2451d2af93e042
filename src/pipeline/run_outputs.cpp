#include "msvio/pipeline/run_outputs.h"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <system_error>
#include <utility>

#include <fmt/format.h>

#include "msvio/io/trajectory_io.h"

namespace msvio {

namespace fs = std::filesystem;

namespace {

/// `path` without a trailing separator, and absolute, so that its parent and name are defined
/// ("out/" and "." have none as written).
fs::path normalized(const std::string& path) {
  fs::path p = fs::absolute(fs::path(path)).lexically_normal();
  if (!p.has_filename() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p;
}

std::string systemReason() { return errno != 0 ? std::string(": ") + std::strerror(errno) : std::string(); }


}  // namespace

Status OutputFolder::checkTarget(const std::string& path, bool replace, const std::vector<std::string>& own_files,
                                 const std::string& force_option) {
  if (path.empty()) return Status::Error("the output folder name is empty");
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory) {
    return Status::Errorf("output folder '{}': {}", path, ec.message());
  }
  if (!fs::exists(st)) return Status::Ok();
  if (!fs::is_directory(st)) return Status::Errorf("output folder '{}' exists and is not a folder", path);
  const fs::path norm = normalized(path);
  if (norm == norm.root_path()) return Status::Errorf("output folder '{}' is the root folder", path);
  for (fs::directory_iterator it(path, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (!replace) {
      return Status::Errorf("output folder '{}' is not empty (it holds '{}'): choose a new folder, or pass {} to "
                            "replace a previous run's outputs",
                            path, name, force_option);
    }
    const bool own = std::find(own_files.begin(), own_files.end(), name) != own_files.end();
    if (!own || it->is_symlink() || !(it->is_regular_file() || it->is_directory())) {
      return Status::Errorf("output folder '{}' holds '{}', which this command does not write: not replaced even with "
                            "{} (remove it, or choose another folder)",
                            path, name, force_option);
    }
  }
  if (ec) return Status::Errorf("output folder '{}': cannot list it: {}", path, ec.message());
  return Status::Ok();
}

Result<OutputFolder> OutputFolder::stage(const std::string& path) {
  const fs::path target = normalized(path);
  std::error_code ec;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  if (ec) return Status::Errorf("cannot create '{}': {}", target.parent_path().string(), ec.message());
  // mkdtemp: a fresh name even if a killed run left its staging folder behind.
  std::string tmpl = target.string() + ".msvio-partial-XXXXXX";
  errno = 0;
  if (::mkdtemp(tmpl.data()) == nullptr) {
    return Status::Errorf("cannot create a folder next to '{}'{}", path, systemReason());
  }
  return OutputFolder(path, tmpl);
}

OutputFolder::OutputFolder(OutputFolder&& other) noexcept
    : target_(std::move(other.target_)), staging_(std::move(other.staging_)), committed_(other.committed_) {
  other.committed_ = true;  // the moved-from object owns nothing
}

OutputFolder::~OutputFolder() {
  if (committed_ || staging_.empty()) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

Status OutputFolder::commit() {
  if (committed_) return Status::Errorf("output folder '{}': already committed", target_);
  std::error_code ec;
  fs::path aside;
  if (fs::is_directory(target_, ec)) {
    if (fs::is_empty(target_, ec)) {
      fs::remove(target_, ec);
    } else {
      // checkTarget allowed replacing it: keep it until the new folder is in place.
      aside = fs::path(staging_ + ".old");
      fs::rename(target_, aside, ec);
    }
    if (ec) return Status::Errorf("cannot replace '{}': {}", target_, ec.message());
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    std::error_code ignored;
    if (!aside.empty()) fs::rename(aside, target_, ignored);  // put the old run back
    return Status::Errorf("cannot rename '{}' to '{}': {}", staging_, target_, ec.message());
  }
  committed_ = true;
  if (!aside.empty()) {
    fs::remove_all(aside, ec);
    if (ec) return Status::Errorf("'{}' was written, but the previous run's '{}' could not be removed: {}", target_,
                                  aside.string(), ec.message());
  }
  return Status::Ok();
}

Status writeTextFile(const std::string& path, const std::string& text) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Errorf("{}: cannot open for writing{}", path, systemReason());
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
  if (!out) return Status::Errorf("{}: write failed{}", path, systemReason());  // errno of this write
  return io::closeOutputStream(out, path);
}

namespace {

const char* const kTimingHeader =
    "#t [ns],frontend [ms],optimize [ms],marginalize [ms],total [ms],features,reprojection_rms "
    "[px],tracked,features_per_camera,"
    "stereo [ms],stereo_matches\n";

/// One timing.csv row; the stream's default format (6 significant digits) is the file's.
void writeTimingRow(std::ostream& s, const KeyframeTiming& t) {
  s << t.t_ns << ',' << t.frontend_ms << ',' << t.optimize_ms << ',' << t.marginalize_ms << ',' << t.total_ms << ','
    << t.features << ',' << t.reprojection_rms_px << ',' << t.tracked << ',';
  for (size_t c = 0; c < t.features_per_camera.size(); ++c) s << (c > 0 ? ";" : "") << t.features_per_camera[c];
  s << ',' << t.stereo_ms << ',' << t.stereo_matches << '\n';
}

}  // namespace

Status writeTimingCsv(const std::string& path, const std::vector<KeyframeTiming>& timings) {
  std::ostringstream s;
  s << kTimingHeader;
  for (const auto& t : timings) writeTimingRow(s, t);
  return writeTextFile(path, s.str());
}

Result<TimingCsvWriter> TimingCsvWriter::open(const std::string& path) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Errorf("{}: cannot open for writing{}", path, systemReason());
  out << kTimingHeader;
  return TimingCsvWriter(path, std::move(out));
}

void TimingCsvWriter::write(const KeyframeTiming& t) { writeTimingRow(out_, t); }

Status TimingCsvWriter::close() { return io::closeOutputStream(out_, path_); }

Result<SelectionCsvWriter> SelectionCsvWriter::open(const std::string& path) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Errorf("{}: cannot open for writing{}", path, systemReason());
  out << "#t [ns],camera,id,u [px],v [px],selected\n";
  return SelectionCsvWriter(path, std::move(out));
}

void SelectionCsvWriter::write(const KeyframeTiming& t) {
  for (const SelectionFeature& f : t.selection) {
    out_ << fmt::format("{},{},{},{:.2f},{:.2f},{}\n", t.t_ns, f.cam_id, f.id, f.px.x(), f.px.y(), f.selected ? 1 : 0);
  }
}

Status SelectionCsvWriter::close() { return io::closeOutputStream(out_, path_); }

Result<OdometryCsvWriter> OdometryCsvWriter::open(const std::string& path) {
  errno = 0;
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return Status::Errorf("{}: cannot open for writing{}", path, systemReason());
  out << "#t [ns],p_x [m],p_y [m],p_z [m],q_x,q_y,q_z,q_w,v_x [m/s],v_y [m/s],v_z [m/s],source,state,segment\n";
  return OdometryCsvWriter(path, std::move(out));
}

void OdometryCsvWriter::write(const OdometryOutput& o) {
  const NavState& x = o.state;
  const Eigen::Quaterniond q = x.q.normalized();
  line_.clear();  // IMU rate: one reused buffer, no allocation per row
  fmt::format_to(std::back_inserter(line_), "{},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{:.9g},{},{},{}\n",
                 o.t_ns, x.p.x(), x.p.y(), x.p.z(), q.x(), q.y(), q.z(), q.w(), x.v.x(), x.v.y(), x.v.z(),
                 enumName(o.source), o.odometry_state ? toString(*o.odometry_state) : "-", o.segment);
  out_.write(line_.data(), static_cast<std::streamsize>(line_.size()));
}

Status OdometryCsvWriter::close() { return io::closeOutputStream(out_, path_); }

Status writeSegmentsCsv(const std::string& path, const std::vector<TrackingSegment>& segments) {
  std::ostringstream s;
  s << "#segment,t_begin [ns],t_end [ns],t_reset [ns],keyframes,end_reason\n";
  for (const auto& sg : segments) {
    s << sg.index << ',' << sg.t_begin_ns << ',' << sg.t_end_ns << ',' << sg.t_reset_ns << ',' << sg.keyframes << ",\""
      << sg.end_reason << "\"\n";
  }
  return writeTextFile(path, s.str());
}

}  // namespace msvio

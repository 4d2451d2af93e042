#pragma once
/// @file Writing a run's output folder (`msvio run`, `msvio demo`) so that it never mixes two
/// runs and never hides a failed write: the files go into a staging folder next to the target,
/// which replaces the target only once every file is complete and closed without error; each
/// file is written through a checked stream whose failure names the file.

#include <fstream>
#include <string>
#include <vector>

#include "msvio/core/status.h"
#include "msvio/pipeline/estimator.h"

namespace msvio {

/// The folder a run writes into. Typical use:
///   if (Status s = OutputFolder::checkTarget(out, force, names); !s.ok()) ...  // usage error
///   auto folder = OutputFolder::stage(out);          // creates `<out>.msvio-partial-XXXXXX`
///   ... write folder->file("summary.json") ...
///   Status s = folder->commit();                      // `<out>` is now this run's, complete
/// Destroyed without commit() (an error, an exception), the staging folder is deleted and the
/// target is left as it was. A process killed outright leaves the staging folder behind, with
/// whatever was flushed into it; the target is never half written.
class OutputFolder {
 public:
  /// Whether `path` may receive a new run: it does not exist, is an empty folder, or — with
  /// `replace` — is a folder that holds nothing but files and folders (no links) named in
  /// `own_files` (a previous run's outputs). Anything else is refused with a message that says why (a
  /// non-empty folder without `replace`: the entry it found and the option to pass; with
  /// `replace`, a foreign entry: --force never deletes files the command did not write).
  static Status checkTarget(const std::string& path, bool replace, const std::vector<std::string>& own_files,
                            const std::string& force_option = "--force");

  /// Creates the staging folder next to `path` (same file system, so commit() is a rename).
  static Result<OutputFolder> stage(const std::string& path);

  OutputFolder(OutputFolder&& other) noexcept;
  OutputFolder& operator=(OutputFolder&&) = delete;
  OutputFolder(const OutputFolder&) = delete;
  OutputFolder& operator=(const OutputFolder&) = delete;
  ~OutputFolder();

  const std::string& target() const { return target_; }
  const std::string& stagingPath() const { return staging_; }
  /// A file inside the staging folder.
  std::string file(const std::string& name) const { return staging_ + "/" + name; }

  /// Puts the staging folder in the target's place: an empty target folder is removed first,
  /// a non-empty one (checkTarget with `replace`) is renamed aside and deleted once the new
  /// folder is in place. Errors name the folders.
  Status commit();

 private:
  OutputFolder(std::string target, std::string staging) : target_(std::move(target)), staging_(std::move(staging)) {}
  std::string target_, staging_;
  bool committed_ = false;
};

/// Writes `text` to `path` (created or truncated) through a checked stream: an error names the
/// file and the system's reason (e.g. "No space left on device").
Status writeTextFile(const std::string& path, const std::string& text);

/// timing.csv: one row per keyframe (KeyframeTiming), with its header line.
Status writeTimingCsv(const std::string& path, const std::vector<KeyframeTiming>& timings);

/// timing.csv written row by row as keyframes finish (`msvio run`), in writeTimingCsv's format:
/// nothing per keyframe stays in memory, and after flush() the file on disk is a valid prefix
/// (header and whole rows) should the process die.
class TimingCsvWriter {
 public:
  /// Creates (truncates) `path` and writes the header line.
  static Result<TimingCsvWriter> open(const std::string& path);
  void write(const KeyframeTiming& t);
  void flush() { out_.flush(); }
  /// Flushes and closes; an error names the file when any write failed (and the system's reason
  /// when the failure shows at this last flush: an earlier one leaves only the stream's state).
  Status close();

 private:
  TimingCsvWriter(std::string path, std::ofstream out) : path_(std::move(path)), out_(std::move(out)) {}
  std::string path_;
  std::ofstream out_;
};

/// selection.csv (docs/formats.md, `msvio run --selection-features`): one row per tracked feature
/// of each keyframe's images — t [ns], camera, feature id, pixel u, v, selected (1: its trail was
/// in the keyframe's optimization, 0: tracked but ignored; thesis Figs. 6.7-6.8).
class SelectionCsvWriter {
 public:
  static Result<SelectionCsvWriter> open(const std::string& path);
  void write(const KeyframeTiming& t);  ///< t.selection's rows
  void flush() { out_.flush(); }
  Status close();

 private:
  SelectionCsvWriter(std::string path, std::ofstream out) : path_(std::move(path)), out_(std::move(out)) {}
  std::string path_;
  std::ofstream out_;
};

/// odometry.csv (docs/formats.md): the final odometry stream with the auxiliary estimator — one
/// row per IMU sample: time, body pose and velocity in the output world frame, the row's source
/// and the odometry state machine's state (4.4.1).
class OdometryCsvWriter {
 public:
  static Result<OdometryCsvWriter> open(const std::string& path);
  void write(const OdometryOutput& o);
  void flush() { out_.flush(); }
  Status close();

 private:
  OdometryCsvWriter(std::string path, std::ofstream out) : path_(std::move(path)), out_(std::move(out)) {}
  std::string path_;
  std::ofstream out_;
  std::string line_;  // the row being formatted (reused)
};

/// segments.csv: one row per tracking segment (TrackingSegment), with its header line.
Status writeSegmentsCsv(const std::string& path, const std::vector<TrackingSegment>& segments);

}  // namespace msvio
